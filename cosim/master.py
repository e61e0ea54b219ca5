"""The master algorithm: plant and controller FMUs joined through the serial-link model on a
fixed communication grid (docs/link.md#the-loop).

Time is counted in ticks of the communication step h. The controller samples every Ts; in
lock-step its command applies from the sampling instant on, free-running it arrives after
both frames' wire time plus the computation time, rounded up to whole ticks. The plant is
stepped from one exchange to the next (a sample, an arrival, a change of the disturbance) in
one fmi2DoStep, and the hot path uses pre-allocated ports, so the master costs little next to
the FMUs.

A run ends as diverged, with the time and the cause, when the vehicle is lost (tilt, position
error), the link is lost (cosim/link.py), or an FMU refuses what the flight made of its inputs
or state (e.g. a state beyond float32 reaching the controller as inf); the time series is kept
up to the last complete sample. A run whose board or its connection fails (TargetFailure: the
emulator gone, a board that stops answering, a serial port error) ends as failed, not
diverged: that is no result of the law; its time series is kept all the same. The loop's
record holds CHUNK samples and is handed on, full, to the indexes and to the time series'
destination, so memory does not grow with the stop time.
"""
from dataclasses import dataclass, field
import ctypes
import math
import time

import numpy as np

from .fmu_instance import FmuError
from .link import SerialLink
from .time_grid import ticks

from .columns import COLUMNS, MEASURED


def _record_layout(*fields):
    """Consecutive slices of the loop's record for (name, width) fields, and its width."""
    slices, start = {}, 0
    for name, width in fields:
        slices[name] = slice(start, start + width)
        start += width
    return slices, start


# The loop's record, one row per sample, laid out as the FMU ports read and write it, so one
# port call fills or reads a run of adjacent fields (run_loop checks the ports' widths):
# plant outputs (q, qd, p_ee) | controller inputs (q, qd as received, q_r, qd_r, qdd_r) |
# controller outputs (Gamma, e) | Gamma as received by the plant | Gamma applied.
RECORD, REC_WIDTH = _record_layout(("state", 18), ("p_ee", 3), ("measured", 18), ("refs", 21), ("sent", 7),
                                   ("error", 7), ("received", 7), ("applied", 7))
REC_STATE, REC_EE, REC_MEASURED, REC_REFS = (RECORD[k] for k in ("state", "p_ee", "measured", "refs"))
REC_SENT, REC_ERROR, REC_RECEIVED, REC_APPLIED = (RECORD[k] for k in ("sent", "error", "received", "applied"))
# byte offsets in a row of doubles, where each port reads or writes
OFF_MEASURED, OFF_CTRL_OUT, OFF_RECEIVED = (8 * RECORD[k].start for k in ("measured", "sent", "received"))
OFF_CTRL_IN = OFF_MEASURED
MAX_TILT = 1.2          # rad: roll or pitch beyond this is a lost aircraft
CHECK_EVERY = 10        # samples between divergence checks (40 ms at Ts = 4 ms)
MAX_POSITION_ERROR = 50.0  # m
CHUNK = 2500            # samples in the loop's record (10 s at Ts = 4 ms), handed on when full
MAX_KEPT_ROWS = 40_000  # rows a streamed run keeps in memory (its figures' copy)


@dataclass
class LoopResult:
    data: np.ndarray               # one row per sample, COLUMNS (streamed: every keep_every-th)
    diverged: bool = False
    divergence: str = ""
    stop_time: float = 0.0
    delay: float = 0.0             # applied command delay (s), on the tick grid
    delay_exact: float = 0.0       # before rounding to ticks
    link: dict = field(default_factory=dict)
    wall_time: float = 0.0
    fmu_time: float = 0.0
    indexes: dict = field(default_factory=dict)   # Table 2's, over every sample
    keep_every: int = 1
    failure: str = ""              # the board or its connection failed (TargetFailure): no control result
    target: dict = field(default_factory=dict)    # a board's figures (cosim/pil/target.py)


class Progress:
    """A one-line progress bar on stderr for runs longer than a second."""

    def __init__(self, total, label, stream=None, enabled=True):
        import sys
        self.total, self.label, self.stream = total, label, stream or sys.stderr
        self.enabled, self.start, self.shown = enabled, time.perf_counter(), -1

    def update(self, done):
        if not self.enabled:
            return
        elapsed = time.perf_counter() - self.start
        percent = int(100 * done / self.total) if self.total else 100
        if percent == self.shown or (elapsed < 1.0 and percent < 100):
            return
        self.shown = percent
        bar = "#" * (percent // 4) + "-" * (25 - percent // 4)
        self.stream.write(f"\r{self.label} [{bar}] {percent:3d}% {elapsed:5.1f}s")
        if percent >= 100:
            self.stream.write("\n")
        self.stream.flush()

    def close(self, done):
        if self.enabled and self.shown >= 0 and self.shown < 100:
            self.stream.write("\n")
            self.stream.flush()


class _Output:
    """Where the loop's record goes each time it is full: the indexes, and either a list of
    blocks (the whole time series in memory) or `series` (series.write(block), streamed) plus a
    copy of every keep_every-th sample, so that memory does not grow with the stop time."""

    def __init__(self, series, n_samples, Ts, mission, free_running):
        self.series, self.Ts, self.mission, self.free_running = series, Ts, mission, free_running
        from .indexes import RunningIndexes   # here: indexes reads its columns from this module
        self.keep_every = 1 if series is None else max(1, math.ceil(n_samples / MAX_KEPT_ROWS))
        self.indexes, self.kept = RunningIndexes(), []

    def add(self, rec, n, first):
        """The record's first n rows, samples first .. first + n - 1."""
        if n <= 0:
            return
        if not self.free_running:   # lock-step: what the plant received is what it applied
            rec[:n, REC_APPLIED] = rec[:n, REC_RECEIVED]
        rows = _assemble(rec[:n], first, self.Ts, self.mission)
        self.indexes.add(rows)
        if self.series is None:
            self.kept.append(rows)
        else:
            self.series.write(rows)
            self.kept.append(rows[(-first) % self.keep_every::self.keep_every].copy())  # a view would keep them all

    def data(self):
        return np.vstack(self.kept) if self.kept else np.empty((0, len(COLUMNS)))


def _fill_references(rec, first, n_samples, Ts, mission):
    """The references of samples first .. into the record's rows."""
    n = min(len(rec), n_samples - first)
    rec[:n, REC_REFS] = np.hstack(mission.sample((first + np.arange(n)) * Ts))


def run_loop(plant, controller, mission, Ts, stop_time, h=1e-3, link=None, progress=None, profile=False,
             series=None, target=None):
    """Fly `mission` with initialized plant and controller instances; returns a LoopResult.

    mission: sample(times) -> (q_r, qd_r, qdd_r), disturbance(t), disturbance_table(times),
    breakpoints (a cosim.mission.Mission). series: None keeps the whole time series in
    result.data; otherwise series.write(block) receives it as it is made, in consecutive blocks
    of rows (COLUMNS), and result.data keeps every result.keep_every-th sample (at most
    MAX_KEPT_ROWS rows). The loop's own record holds CHUNK samples.

    target: the controller runs on a board (cosim.pil.target.PilTarget, whose link is used):
    each exchange goes through it, and `controller` is its float64 shadow on the same inputs."""
    link = target.link if target is not None else (link or SerialLink())
    n_ts, n_stop = ticks(Ts, h), ticks(stop_time, h)
    if n_ts < 1:
        raise ValueError(f"Ts = {Ts} s is shorter than the communication step h = {h} s")
    free_running = link.settings.mode == "free-running"
    delay_exact = link.nominal_delay() if free_running else 0.0
    compute, byte_time = link.settings.compute_time, link.settings.byte_time()
    breakpoints = sorted({math.ceil(round(t / h, 9)) for t in mission.breakpoints if 0 < t < stop_time})

    plant_out = plant.port("q", "qd", "p_ee")
    plant_gamma, plant_delta = plant.port("Gamma"), plant.port("delta")
    ctrl_in = controller.port("q", "qd", "q_r", "qd_r", "qdd_r")
    ctrl_out = controller.port("Gamma", "e")
    for port, first_field, last_field in ((plant_out, "state", "p_ee"), (ctrl_in, "measured", "refs"),
                                          (ctrl_out, "sent", "error"), (plant_gamma, "received", "received")):
        width = RECORD[last_field].stop - RECORD[first_field].start
        if port.n != width:   # the record's layout is the ports' order; a new variable must move it
            raise ValueError(f"{port.names}: {port.n} values, the loop's record has {width} for them")
    # Until a first good frame each receiver holds its own input's value at initialization.
    link.begin(Ts, controller.port("q", "qd").get(), plant_gamma.get())
    faulty = link.uplink.faulty
    # The hot path calls the FMUs' and the codec's C functions with ready ctypes arguments
    # (see raw_function) on the rows of one record: each value is written where it is kept.
    plant_step, ctrl_step = plant._raw_do_step, controller._raw_do_step
    pc, cc = ctypes.c_void_p(plant.component), ctypes.c_void_p(controller.component)
    Ts_c, c_double = ctypes.c_double(Ts), ctypes.c_double
    uplink, downlink = link.uplink.send_at, link.downlink.send_at
    plant_get, ctrl_set, ctrl_get, gamma_set = plant_out.get_into, ctrl_in.set_from, ctrl_out.get_into, \
        plant_gamma.set_from

    n_samples = n_stop // n_ts + 1
    n_rec = min(n_samples, CHUNK)
    rec = np.full((n_rec, REC_WIDTH), np.nan)
    out = _Output(series, n_samples, n_ts * h, mission, free_running)
    first = 0                                        # the sample in the record's first row
    _fill_references(rec, first, n_samples, n_ts * h, mission)
    base, stride = rec.ctypes.data, rec.strides[0]
    in_flight = []                                   # free-running: (arrival tick, Gamma as received)
    applied = np.zeros(7) if free_running else None
    plant_delta.set(mission.disturbance(0.0))
    if free_running:
        applied[:] = plant_gamma.get()
    position_ref = rec[:, REC_REFS][:, 1:4]
    clock = time.perf_counter if profile else (lambda: 0.0)  # timing every call costs a little
    result = LoopResult(np.empty((0, len(COLUMNS))), delay_exact=delay_exact, keep_every=out.keep_every)
    wall0, fmu_time = time.perf_counter(), 0.0
    bp, sample, tick, completed, i = 0, 0, 0, 0, 0
    next_bp = breakpoints[0] if breakpoints else n_stop + 1
    bar = progress or Progress(n_stop, "", enabled=False)
    try:
        if target is not None:
            target.begin(controller, n_ts * h, n_samples)
            board_exchange = target.exchange
        for sample in range(n_samples):
            i = sample - first
            if i == n_rec:   # the record is full: hand it on and start again at its first row
                out.add(rec, n_rec, first)
                first, i = sample, 0
                _fill_references(rec, first, n_samples, n_ts * h, mission)
            tick = sample * n_ts
            t = tick * h
            if tick == next_bp:
                plant_delta.set(mission.disturbance(t))
                bp += 1
                next_bp = breakpoints[bp] if bp < len(breakpoints) else n_stop + 1
            # -- the exchange at the sampling instant --
            row = base + i * stride
            c0 = clock()
            plant_get(row)
            c1 = clock()
            if sample % CHECK_EVERY == 0:
                _check(rec[i, 0:6].tolist(), position_ref[i].tolist(), t)
            if target is None:
                bytes_up = uplink(row, row + OFF_MEASURED)
                c2 = clock()
                ctrl_set(row + OFF_CTRL_IN)
                ctrl_get(row + OFF_CTRL_OUT)
                c3 = clock()
                fmu_time += (c1 - c0) + (c3 - c2)
                bytes_down = downlink(row + OFF_CTRL_OUT, row + OFF_RECEIVED)
                compute_k = compute
            else:   # the board computes; its own computation time when it is known
                bytes_up, bytes_down, board_compute = board_exchange(sample, rec[i], ctrl_set, ctrl_get,
                                                                     row + OFF_CTRL_IN)
                compute_k = compute if board_compute is None else board_compute
            if free_running:  # the frames actually sent, escapes included, in whole ticks
                arrival = tick + math.ceil(round(((bytes_up + bytes_down) * byte_time + compute_k) / h, 9))
                result.delay = max(result.delay, (arrival - tick) * h)
                in_flight.append((arrival, rec[i, REC_RECEIVED].copy()))
                while in_flight and in_flight[0][0] <= tick:
                    applied[:] = in_flight.pop(0)[1]
                    plant_gamma.set(applied)
                rec[i, REC_APPLIED] = applied
            completed = sample + 1
            if faulty:
                lost = link.lost(Ts)
                if lost:
                    raise Diverged(f"t = {t:.3f} s: {lost}")
            end = min(tick + n_ts, n_stop)
            if end == tick:
                break
            # -- the controller holds its command; the plant runs to the next sample, stopping
            #    where the disturbance changes or a command arrives --
            c0 = clock()
            if not free_running:   # lock-step: the command applies from its sampling instant
                gamma_set(row + OFF_RECEIVED)
            t_c = c_double(t)
            status = ctrl_step(cc, t_c, Ts_c, 1)
            if status > 1:
                controller._raise("fmi2DoStep", status)
            while True:
                stop = end
                if next_bp < stop:
                    stop = next_bp
                if in_flight and in_flight[0][0] < stop:
                    stop = in_flight[0][0]
                if stop - tick == n_ts:   # the common case: one whole period, no event inside
                    status = plant_step(pc, t_c, Ts_c, 1)
                else:
                    status = plant_step(pc, c_double(tick * h), c_double((stop - tick) * h), 1)
                if status > 1:
                    plant._raise("fmi2DoStep", status)
                tick = stop
                if tick == end:
                    break
                if tick == next_bp:
                    plant_delta.set(mission.disturbance(tick * h))
                    bp += 1
                    next_bp = breakpoints[bp] if bp < len(breakpoints) else n_stop + 1
                while in_flight and in_flight[0][0] <= tick:
                    applied[:] = in_flight.pop(0)[1]
                    plant_gamma.set(applied)
            fmu_time += clock() - c0
            if sample % 250 == 0:
                bar.update(tick)
    except Diverged as e:
        result.diverged, result.divergence = True, str(e)
    except FmuError as e:   # an FMU refused what the flight made of its inputs or state
        result.diverged, result.divergence = True, f"t = {tick * h:.3f} s: {_refusal(rec[i], e)}"
    except TargetFailure as e:   # the board, not the law: no control result
        result.failure = str(e)
    out.add(rec, completed - first, first)
    if not (result.diverged or result.failure):
        bar.update(n_stop)
    bar.close(tick)
    result.wall_time = time.perf_counter() - wall0
    result.fmu_time = fmu_time
    result.data, result.indexes = out.data(), out.indexes.result()
    result.stop_time = (completed - 1) * (n_ts * h) if completed else 0.0
    result.link = {name: vars(ch.stats) for name, ch in (("uplink", link.uplink), ("downlink", link.downlink))}
    if delay_exact:
        result.link["delay_exact"] = delay_exact
        result.link["delay_applied"] = result.delay
    return result


def _assemble(r, first, Ts, mission):
    """Record rows r, samples first .., as COLUMNS."""
    t = (first + np.arange(len(r))) * Ts
    return np.column_stack([t, r[:, REC_STATE], r[:, REC_MEASURED], r[:, REC_REFS], r[:, REC_ERROR],
                            r[:, REC_SENT], r[:, REC_APPLIED], mission.disturbance_table(t), r[:, REC_EE]])


class Diverged(Exception):
    """The law lost the vehicle or the link, or an FMU refused what the flight made: a result."""


class TargetFailure(RuntimeError):
    """The board the law flies on, or the connection to it, failed (cosim/pil/): the run is
    failed, not diverged, since nothing about the law is known from it."""


def _check(x, position_ref, t):
    """Raise Diverged when the vehicle is lost; x = q[0:6], position_ref = (x, y, z) as lists.
    (The plant itself refuses non-finite states.)"""
    tilt = max(abs(x[0]), abs(x[1]))
    position_error = max(abs(a - b) for a, b in zip(x[3:6], position_ref))
    if tilt > MAX_TILT:
        raise Diverged(f"t = {t:.3f} s: |roll| or |pitch| = {tilt:.2f} rad exceeds {MAX_TILT} rad "
                       f"(phi = {x[0]:.3f}, theta = {x[1]:.3f}, {_where(x)})")
    if position_error > MAX_POSITION_ERROR:
        raise Diverged(f"t = {t:.3f} s: position error {position_error:.1f} m exceeds {MAX_POSITION_ERROR} m "
                       f"({_where(x)})")


def _refusal(row, error):
    """Why an FMU refused a call in the loop; names the values that overflowed float32 on the
    link when that is what the controller was refusing."""
    overflowed = [f"{name} = {v:g}" for name, v in zip(COLUMNS[MEASURED], row[REC_MEASURED]) if math.isinf(v)]
    if not overflowed:
        return str(error)
    more = ", ..." if len(overflowed) > 3 else ""
    return f"the measurement overflowed float32 on the link ({', '.join(overflowed[:3])}{more}); {error}"


def _where(x):
    return f"position = ({x[3]:.2f}, {x[4]:.2f}, {x[5]:.2f}) m"
