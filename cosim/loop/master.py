"""The master algorithm: plant and controller FMUs joined through the serial-link model on a
fixed communication grid (docs/link.md#the-loop).

Time is counted in ticks of the communication step h. The controller samples every Ts; in
lock-step its command applies from the sampling instant on, free-running it arrives after
both frames' wire time plus the computation time, rounded up to whole ticks. The plant is
stepped from one exchange to the next (a sample, an arrival, a change of the disturbance) in
one fmi2DoStep, and the hot path uses pre-allocated ports, so the master costs little next to
the FMUs.

A run ends as diverged, with the time and the cause, when the vehicle is lost (tilt, position
error), the link is lost (cosim/loop/link.py), or an FMU refuses what the flight made of its inputs
or state (e.g. a state beyond float32 reaching the controller as inf); the time series is kept
up to the last complete sample. A run whose board or its connection fails (TargetFailure: the
emulator gone, a board that stops answering, a serial port error), or whose FMU fails
(fmi2Fatal, or a user's controller's error on finite inputs: _crashed), ends as failed, not
diverged: that is no result of the law; its time series is kept all the same. The loop's
record holds CHUNK samples and is handed on, full, to the indexes and to the time series'
destination, so memory does not grow with the stop time.

The algorithm is here; the record, the observers, the targets and the wiring are beside it
(cosim/loop/__init__.py).
"""
from dataclasses import dataclass, field
import ctypes
import math
import time

import numpy as np

from ..columns import COLUMNS, MEASURED
from .fmu_instance import FATAL, FmuError
from ..time_grid import ticks
from . import record
from .observers import IndexesObserver, Progress, SeriesObserver
from .record import OFF_RECEIVED, REC_APPLIED, REC_MEASURED, REC_RECEIVED, REC_REFS, REC_SENSED, REC_STATE
from .sensor import Sensor
from .targets import FmuTarget

MASTERS = ("auto", "native", "fmpy")

MAX_TILT = 1.2          # rad: roll or pitch beyond this is a lost aircraft
CHECK_EVERY = 10        # samples between divergence checks (40 ms at Ts = 4 ms)
MAX_POSITION_ERROR = 50.0  # m
PROGRESS_EVERY = 250    # samples between progress bar updates


@dataclass
class LoopResult:
    data: np.ndarray               # one row per sample, COLUMNS (streamed: every keep_every-th)
    diverged: bool = False
    divergence: str = ""
    stop_time: float = 0.0         # the last sample's time
    asked_stop_time: float = 0.0   # the stop time asked for: later when it is no multiple of Ts
    delay: float = 0.0             # applied command delay (s), on the tick grid
    delay_exact: float = 0.0       # before rounding to ticks
    link: dict = field(default_factory=dict)
    wall_time: float = 0.0
    fmu_time: float = 0.0
    indexes: dict = field(default_factory=dict)   # Table 2's, over every sample
    keep_every: int = 1
    failure: str = ""              # the board or its connection failed (TargetFailure): no control result
    target: dict = field(default_factory=dict)    # a board's figures (cosim/pil/target.py)
    master: str = ""               # the master that flew it: native or fmpy (cosim/loop/native.py)
    master_reason: str = ""        # why not the native one ('' when it was)


class _Plant:
    """The plant FMU's ports and its raw fmi2DoStep, with the master's grid (ticks of h)."""

    def __init__(self, plant, h):
        out = plant.port("q", "qd", "p_ee")
        if out.n != record.width("state", "p_ee"):
            raise ValueError(f"{out.names}: {out.n} values, the loop's record has {record.width('state', 'p_ee')}")
        self.get_into, self.gamma, self.delta = out.get_into, plant.port("Gamma"), plant.port("delta")
        if self.gamma.n != record.width("received", "received"):
            raise ValueError(f"{self.gamma.names}: {self.gamma.n} values, the record has "
                             f"{record.width('received', 'received')}")
        self.plant, self.h, self.tick = plant, h, 0
        self.raw_step, self.component = plant._raw_do_step, ctypes.c_void_p(plant.component)

    def step(self, tick, n_ticks):
        """fmi2DoStep from tick over n_ticks."""
        status = self.raw_step(self.component, ctypes.c_double(tick * self.h), ctypes.c_double(n_ticks * self.h), 1)
        if status > 1:
            self.plant._raise("fmi2DoStep", status)


class _Events:
    """Where the plant's step must stop inside a period: the disturbance's changes (the
    mission's breakpoints) and, free-running, each command's arrival."""

    def __init__(self, plant, mission, stop_time, n_stop, h, free_running):
        self.plant, self.mission, self.h, self.n_stop = plant, mission, h, n_stop
        self.breakpoints = sorted({math.ceil(round(t / h, 9)) for t in mission.breakpoints if 0 < t < stop_time})
        self.bp, self.in_flight = 0, []             # (arrival tick, Gamma as received)
        self.next_bp = self.breakpoints[0] if self.breakpoints else n_stop + 1
        self.applied = np.zeros(len(plant.gamma.names)) if free_running else None
        plant.delta.set(mission.disturbance(0.0))
        if free_running:
            self.applied[:] = plant.gamma.get()

    def disturbance_at(self, tick):
        if tick == self.next_bp:
            self.plant.delta.set(self.mission.disturbance(tick * self.h))
            self.bp += 1
            self.next_bp = self.breakpoints[self.bp] if self.bp < len(self.breakpoints) else self.n_stop + 1

    def arrivals_at(self, tick):
        while self.in_flight and self.in_flight[0][0] <= tick:
            self.applied[:] = self.in_flight.pop(0)[1]
            self.plant.gamma.set(self.applied)

    def next_stop(self, end):
        stop = self.next_bp if self.next_bp < end else end
        if self.in_flight and self.in_flight[0][0] < stop:
            stop = self.in_flight[0][0]
        return stop


@dataclass
class _Cursor:
    """Where the flight is, for the block that flies next and for the outcome of a stop."""
    sample: int = 0       # the sample being flown (the next one, between blocks)
    completed: int = 0    # samples whose exchange is done
    tick: int = 0
    max_delay: int = 0    # free-running: the longest command delay applied, in ticks
    check_failed: object = None   # raise Diverged for the current sample's row (the native loop's stops)
    link_lost: object = None


def run_loop(plant, controller, mission, Ts, stop_time, h=None, link=None, progress=None, profile=False,
             series=None, target=None, master="auto", keep_rows=True, sensor=None, observers=()):
    """Fly `mission` with initialized plant and controller instances; returns a LoopResult.

    mission: sample(times) -> (q_r, qd_r, qdd_r), disturbance(t), disturbance_table(times),
    breakpoints (a cosim.mission.Mission). series: None keeps the whole time series in
    result.data; otherwise series.write(block) receives it as it is made and result.data keeps
    every result.keep_every-th sample; keep_rows=False keeps none (result.data is empty). target: where the controller runs (cosim/loop/targets.py;
    default the controller FMU over `link`); a board's target brings its own link and uses
    `controller` as its float64 shadow. sensor: a SensorSettings (cosim/loop/sensor.py), what
    the sensors add to q and qd before the uplink (none by default). observers: more consumers of
    the record after the built-in ones (cosim/loop/observers.py), each given every block, read-only.
    master: 'native' (the loop in C, cosim/loop/native.py), 'fmpy' (the loop here, the reference)
    or 'auto' (native wherever it flies the run)."""
    target = target or FmuTarget(link, profile)
    link = target.link
    h = h or plant_step(plant)
    n_ts, n_stop = ticks(Ts, h), ticks(stop_time, h)
    if n_ts < 1:
        raise ValueError(f"Ts = {Ts} s is shorter than the communication step h = {h} s")
    master, why = choose_master(master, plant, controller, target, profile, n_ts, h)
    period = n_ts * h                              # Ts on the tick grid
    free_running = link.settings.mode == "free-running"
    result = LoopResult(np.empty((0, len(COLUMNS))), delay_exact=link.nominal_delay() if free_running else 0.0,
                        master=master, master_reason=why, asked_stop_time=stop_time)
    p = _Plant(plant, h)
    # Until a first good frame each receiver holds its own input's value at initialization.
    link.begin(Ts, controller.port("q", "qd").get(), p.gamma.get())
    n_samples = n_stop // n_ts + 1
    rec, first = record.new(n_samples), 0          # first: the sample in the record's first row
    sensor = Sensor(sensor, Ts) if sensor is not None and sensor.active() else None
    _next_block(rec, first, n_samples, period, mission, sensor)
    series_out = SeriesObserver(series, n_samples, keep_rows)
    observers, result.keep_every = (IndexesObserver(), series_out, *observers), series_out.keep_every
    events = _Events(p, mission, stop_time, n_stop, h, free_running)
    bar = progress or Progress(n_stop, "", enabled=False)
    cursor = _Cursor()

    def check_failed():   # the native loop stopped where _check raises
        i = cursor.sample - first
        _check(rec[i, 0:6].tolist(), rec[i, REC_REFS][1:4].tolist(), cursor.tick * h)
        raise RuntimeError(f"the native loop and _check disagree on sample {cursor.sample}")

    def link_lost():
        raise Diverged(f"t = {cursor.tick * h:.3f} s: {link.lost(Ts)}")

    cursor.check_failed, cursor.link_lost = check_failed, link_lost
    wall0, samples = time.perf_counter(), None
    try:
        target.begin(controller, period, n_samples, sensed=sensor is not None)
        if master == "native":
            from .native import NativeSamples
            samples = NativeSamples(p, controller, link, events, Ts, h, n_ts, n_stop, n_samples,
                                    (MAX_TILT, MAX_POSITION_ERROR, CHECK_EVERY), sensor)
        else:
            samples = _PythonSamples(p, controller, target, link, events, Ts, h, n_ts, n_stop, bar, profile, sensor)
        while cursor.sample < n_samples:
            if cursor.sample - first == len(rec):   # the record is full: hand it on, start again at its first row
                _hand_on(observers, rec, len(rec), first, period, mission, free_running)
                first = cursor.sample
                _next_block(rec, first, n_samples, period, mission, sensor)
            finished = samples.fly(rec, first, min(first + len(rec), n_samples), cursor)
            bar.update(cursor.tick)
            if finished:
                break
    except Diverged as e:
        result.diverged, result.divergence = True, str(e)
    except FmuError as e:   # an FMU refused what the flight made of its inputs or state, or it failed
        row = rec[cursor.sample - first]
        if _crashed(e, row):
            result.failure = f"t = {p.tick * h:.3f} s: {e}"
        else:
            result.diverged, result.divergence = True, f"t = {p.tick * h:.3f} s: {_refusal(row, e)}"
    except TargetFailure as e:   # the board, not the law: no control result
        result.failure = str(e)
    result.delay = cursor.max_delay * h
    _hand_on(observers, rec, cursor.completed - first, first, period, mission, free_running)
    fmu_time = (samples.fmu_time if samples is not None else 0.0) + getattr(target, "fmu_time", 0.0)
    return _finish(result, observers, link, bar, n_stop, cursor.tick, cursor.completed, period, wall0, fmu_time)


def plant_step(plant):
    """The plant FMU's own internal step (its h_int), the master's communication step: every
    exchange falls on its grid."""
    return float(plant.variable("h_int").start)


class MasterUnavailable(ValueError):
    """--master native asked for a run that only the fmpy master flies (exit 2)."""


def choose_master(master, plant, controller, target, profile, n_ts, h):
    """(the master that flies the run, why it is not the native one: '' when it is)."""
    if master not in MASTERS:
        raise MasterUnavailable(f"master {master!r}: expected one of {', '.join(MASTERS)}")
    if master == "fmpy":
        return "fmpy", "asked for"
    from .native import library, not_covered
    why = not_covered(plant, controller, target, profile, target.link, n_ts, h)
    if not why:
        try:
            library()
        except Exception as e:   # noqa: BLE001 - no compiler, or a broken one: the fmpy master flies
            why = f"the native loop could not be built ({' '.join(str(e).split())[:200]})"
    if why and master == "native":
        raise MasterUnavailable(f"--master native: not for this run: {why} (--master fmpy or auto flies it)")
    return ("fmpy", why) if why else ("native", "")


class _PythonSamples:
    """The sample loop on fmpy's loaded FMUs, from Python: the reference the native loop
    equals bit for bit. The hot path uses pre-allocated ports and raw fmi2 calls."""

    def __init__(self, p, controller, target, link, events, Ts, h, n_ts, n_stop, bar, profile, sensor):
        self.p, self.controller, self.target, self.link, self.events = p, controller, target, link, events
        self.sensor = sensor
        self.Ts, self.h, self.n_ts, self.n_stop, self.bar = Ts, h, n_ts, n_stop, bar
        self.clock = time.perf_counter if profile else (lambda: 0.0)
        self.fmu_time = 0.0

    def fly(self, rec, first, stop, cursor):
        """Samples cursor.sample .. stop - 1 into rec (sample first in its first row); True when
        the stop time is reached."""
        p, controller, events, link, h, n_ts, n_stop = (self.p, self.controller, self.events, self.link, self.h,
                                                        self.n_ts, self.n_stop)
        free_running, faulty, exchange = events.applied is not None, link.uplink.faulty, self.target.exchange
        compute, byte_time = link.settings.compute_time, link.settings.byte_time()
        base, stride, position_ref = rec.ctypes.data, rec.strides[0], rec[:, REC_REFS][:, 1:4]
        step_ctrl, cc = controller._raw_do_step, ctypes.c_void_p(controller.component)
        plant_step, pc = p.raw_step, p.component
        Ts_c, clock, fmu_time, sensor = ctypes.c_double(self.Ts), self.clock, 0.0, self.sensor
        try:
            for sample in range(cursor.sample, stop):
                cursor.sample, i = sample, sample - first
                tick = p.tick = cursor.tick = sample * n_ts
                if tick == events.next_bp:
                    events.disturbance_at(tick)
                row, c0 = base + i * stride, clock()          # -- the exchange at the sampling instant --
                p.get_into(row)
                fmu_time += clock() - c0
                if sensor is not None:   # what the uplink sends: the sensors' reading
                    rec[i, REC_SENSED] = sensor.measure(rec[i, REC_STATE], i)
                if sample % CHECK_EVERY == 0:
                    _check(rec[i, 0:6].tolist(), position_ref[i].tolist(), tick * h)
                bytes_up, bytes_down, board_compute = exchange(sample, rec[i], row)
                if free_running:  # the frames actually sent, escapes included, in whole ticks
                    delay = (bytes_up + bytes_down) * byte_time + (compute if board_compute is None else board_compute)
                    arrival = tick + math.ceil(round(delay / h, 9))
                    cursor.max_delay = max(cursor.max_delay, arrival - tick)
                    events.in_flight.append((arrival, rec[i, REC_RECEIVED].copy()))
                    events.arrivals_at(tick)
                    rec[i, REC_APPLIED] = events.applied
                cursor.completed = sample + 1
                if faulty and link.lost(self.Ts):
                    cursor.link_lost()
                end = min(tick + n_ts, n_stop)
                if end == tick:
                    return True
                c0 = clock()   # -- the controller holds its command; the plant runs to the next sample --
                if not free_running:   # lock-step: the command applies from its sampling instant
                    p.gamma.set_from(row + OFF_RECEIVED)
                t_c = ctypes.c_double(tick * h)
                status = step_ctrl(cc, t_c, Ts_c, 1)
                if status > 1:
                    controller._raise("fmi2DoStep", status)
                if end - tick == n_ts and events.next_bp >= end and not events.in_flight:   # the common case
                    status = plant_step(pc, t_c, Ts_c, 1)
                    if status > 1:
                        p.plant._raise("fmi2DoStep", status)
                    p.tick = cursor.tick = end
                else:   # an event inside the period, or the last, shorter one
                    p.tick = cursor.tick = _advance(p, events, tick, end, n_ts, t_c, Ts_c)
                fmu_time += clock() - c0
                if sample % PROGRESS_EVERY == 0:
                    self.bar.update(cursor.tick)
            cursor.sample = stop
            return False
        finally:
            self.fmu_time += fmu_time


def _advance(p, events, tick, end, n_ts, t_c, Ts_c):
    """The plant from tick to end, stopping where the disturbance changes or a command
    arrives (applied there); returns end."""
    while True:
        stop = events.next_stop(end)
        if stop - tick == n_ts:   # the common case: one whole period, no event inside
            status = p.raw_step(p.component, t_c, Ts_c, 1)
            if status > 1:
                p.plant._raise("fmi2DoStep", status)
        else:
            p.step(tick, stop - tick)
        tick = p.tick = stop     # where a refusal of the next step is reported
        if tick == end:
            return tick
        events.disturbance_at(tick)
        events.arrivals_at(tick)


def _next_block(rec, first, n_samples, Ts, mission, sensor):
    """The record's next block from sample `first` on: its references and its sensor noise."""
    record.fill_references(rec, first, n_samples, Ts, mission)
    if sensor is not None:
        sensor.draw(first, min(len(rec), n_samples - first))


def _hand_on(observers, rec, n, first, Ts, mission, free_running):
    """The record's first n rows, samples first .. first + n - 1, to every observer."""
    if n <= 0:
        return
    if not free_running:   # lock-step: what the plant received is what it applied
        rec[:n, REC_APPLIED] = rec[:n, REC_RECEIVED]
    rows = record.assemble(rec[:n], first, Ts, mission)
    rows.flags.writeable = False     # the series keeps these rows: an observer of the user's only reads them
    for observer in observers:
        observer.add(rows, first)


def _finish(result, observers, link, bar, n_stop, tick, completed, Ts, wall0, fmu_time):
    if not (result.diverged or result.failure):
        bar.update(n_stop)
    bar.close(tick)
    indexes, series = observers[:2]
    result.wall_time, result.fmu_time = time.perf_counter() - wall0, fmu_time
    result.data, result.indexes = series.data(), indexes.result()
    result.stop_time = (completed - 1) * Ts if completed else 0.0
    result.link = {name: vars(ch.stats) for name, ch in (("uplink", link.uplink), ("downlink", link.downlink))}
    if result.delay_exact:
        result.link["delay_exact"] = result.delay_exact
        result.link["delay_applied"] = result.delay
    return result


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


def _crashed(error, row):
    """Is the FMU's error a failure of the FMU rather than a result of the law
    (docs/faults.md#divergence)? fmi2Fatal always is. An fmi2Error or fmi2Discard of one of our
    FMUs never is: each refuses a value the flight made. A user's FMU's is, unless what the
    controller had received was not finite (a state beyond float32's range reaches it as inf)."""
    if error.status >= FATAL:
        return True
    return not error.refuses_values and bool(np.all(np.isfinite(row[REC_MEASURED])))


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
