"""The native master: run_loop's sample loop in C (cosim/loop/native_loop.c), one call per block
of the record, calling the FMUs' fmi2 functions through the loaded binaries' own pointers. The
FMUs are still loaded, instantiated and initialized through fmpy; the C loop releases the GIL
(ctypes does, for a CDLL's call) while it flies.

It flies what the fmpy master flies, bit for bit (tests/test_native_loop.py), except what it
leaves to that master (`not_covered` names why): a board (--target), whose exchange is a
conversation with the board in Python; a profiled run, which times each FMU call from Python;
and an instance wrapped in Python, whose calls the C would bypass. Two things fly natively with
a call back into Python from C: a faulty link's frames go through the link model there, so
that its random faults stay the reference's own, and a user's controller FMU that lacks some of
the loop's optional variables is set and read through its ports there, which supply them."""
import ctypes
import math

import numpy as np

from .external_instance import LoopPort
from .fmu_instance import FmuInstance, raw_function
from .record import (OFF_APPLIED, OFF_CTRL_IN, OFF_CTRL_OUT, OFF_MEASURED, OFF_RECEIVED, OFF_SENSED, REC_REFS,
                     REC_WIDTH)
from .targets import ControllerPorts, FmuTarget

_CALLS = ("fmi2DoStep", "fmi2SetReal", "fmi2GetReal")
(BLOCK_DONE, FINISHED, CHECK_FAILED, FMU_ERROR, LINK_LOST, CALLBACK_ERROR, TOO_MANY_IN_FLIGHT,
 LINK_ERROR) = range(8)
MAX_IN_FLIGHT, N_GAMMA = 64, 7      # native_loop.h's NATIVE_MAX_IN_FLIGHT, NATIVE_N_GAMMA

_vp, _i64, _dbl = ctypes.c_void_p, ctypes.c_int64, ctypes.c_double
SEND = ctypes.CFUNCTYPE(_i64, _i64, _vp, _vp)
LOST = ctypes.CFUNCTYPE(_i64)
EXCHANGE = ctypes.CFUNCTYPE(_i64, _vp)


class _Fmu(ctypes.Structure):
    _fields_ = [("component", _vp), ("do_step", _vp), ("set_real", _vp), ("get_real", _vp)]


class _Flight(ctypes.Structure):
    """struct native_flight (cosim/loop/native_loop.h), field for field."""
    _fields_ = ([("plant", _Fmu), ("controller", _Fmu)]
                + [(name, _vp) for name in ("plant_out_vr", "plant_gamma_vr", "plant_delta_vr", "ctrl_in_vr",
                                            "ctrl_out_vr")]
                + [(name, _i64) for name in ("n_plant_out", "n_delta", "n_ctrl_in", "n_ctrl_out", "n_up", "n_down",
                                             "row_width", "off_measured", "off_refs", "off_ctrl_in", "off_ctrl_out",
                                             "off_received", "off_applied")]
                + [(name, _dbl) for name in ("h", "Ts", "max_tilt", "max_position_error")]
                + [(name, _i64) for name in ("n_ts", "n_stop", "n_samples", "check_every", "free_running", "faulty",
                                             "n_breakpoints")]
                + [("breakpoint_ticks", _vp), ("breakpoint_values", _vp), ("n_delay", _i64), ("delay_ticks", _vp),
                   ("up_counters", _vp), ("down_counters", _vp), ("up_frame", _vp), ("down_frame", _vp),
                   ("send", SEND), ("lost", LOST), ("exchange", EXCHANGE), ("sensed", _i64), ("off_sensed", _i64),
                   ("noise_first", _i64), ("noise", _vp), ("resolution", _vp)]
                + [(name, _i64) for name in ("sample", "tick", "plant_tick", "completed", "bp", "next_bp", "max_delay",
                                             "up_first_good", "down_first_good", "in_flight_head", "in_flight_count")]
                + [("in_flight_arrival", _i64 * MAX_IN_FLIGHT), ("in_flight_gamma", (_dbl * N_GAMMA) * MAX_IN_FLIGHT),
                   ("applied", _dbl * N_GAMMA), ("error_fmu", _i64), ("error_call", _i64), ("error_status", _i64)])


_LIB = None


def library(path=None):
    """The native loop's shared library, built on first use and checked against _Flight; path:
    load that build of it instead (the sanitizer test's), for the rest of the process."""
    global _LIB
    if _LIB is None or path is not None:
        if path is None:
            from ..fmubuild.builder import build_native_loop
            path = build_native_loop()
        lib = ctypes.CDLL(str(path))
        lib.native_fly.argtypes = [ctypes.POINTER(_Flight), _vp, _i64, _i64]
        lib.native_fly.restype = ctypes.c_int
        _check_layout(lib)
        _LIB = lib
    return _LIB


class _Field(ctypes.Structure):
    """struct native_field (cosim/loop/native_loop.h)."""
    _fields_ = [("name", ctypes.c_char_p), ("offset", ctypes.c_size_t), ("size", ctypes.c_size_t), ("kind", _i64)]


INTEGER, FLOATING, POINTER, STRUCT, INTEGER_ARRAY, FLOATING_ARRAY = range(6)     # enum native_field_kind


def _kind(ctype):
    if issubclass(ctype, ctypes.Array):
        element = ctype._type_
        while issubclass(element, ctypes.Array):
            element = element._type_
        return {_i64: INTEGER_ARRAY, _dbl: FLOATING_ARRAY}.get(element, STRUCT)
    if ctype is _i64:
        return INTEGER
    if ctype is _dbl:
        return FLOATING
    return POINTER if ctype is _vp or issubclass(ctype, ctypes._CFuncPtr) else STRUCT


def mirror_layout(flight=None):
    """(name, offset, size, kind) of each field of the Python mirror, and ("sizeof", size, size, STRUCT)."""
    flight = _Flight if flight is None else flight
    return [(name, getattr(flight, name).offset, ctypes.sizeof(ctype), _kind(ctype)) for name, ctype in flight._fields_] \
        + [("sizeof", ctypes.sizeof(flight), ctypes.sizeof(flight), STRUCT)]


def _check_layout(lib):
    """The C struct's fields (names in order, offsets, sizes, kinds) and size equal the mirror's:
    a field added, moved, renamed or of another type on one side only fails here."""
    ours = mirror_layout()
    n = len(ours) + 1
    fields = (_Field * n)()
    lib.native_flight_layout.restype = ctypes.c_size_t
    count = lib.native_flight_layout(fields, ctypes.c_size_t(n))
    theirs = [(f.name.decode(), f.offset, f.size, f.kind) for f in fields[:count]]
    if theirs != ours:
        differ = next((f"C {c}, Python {p}" for c, p in zip(theirs, ours) if c != p),
                      f"{len(theirs)} fields in C, {len(ours)} in Python")
        raise RuntimeError(f"cosim/loop/native.py's _Flight does not match native_loop.h (name, offset, size, "
                           f"kind): first difference {differ}")


def known_not_covered(on_board=False, scenario=None):
    """Why the native loop will not fly a run of this scenario, on a board (--target) or not, as
    far as can be known before any FMU is loaded ('' when nothing yet says so; not_covered has
    the last word)."""
    if on_board:
        return "a board's exchange (--target) is a conversation with the board in Python"
    if scenario is not None:
        from ..scenario import communication_step
        from ..time_grid import ticks
        from .link import SerialLink
        h = communication_step()
        link = SerialLink(scenario.link)
        if most_in_flight(link, ticks(scenario.Ts, h), h) > MAX_IN_FLIGHT:
            return _too_many_in_flight(link)
    return ""


def delay_ticks(link, h):
    """Free-running: a command's delay in ticks for each count of bytes of its two frames, as
    the fmpy master computes it (the same expression, so the same rounding)."""
    settings, most = link.settings, sum(2 + 2 * (3 + 4 * ch.n_values) for ch in (link.uplink, link.downlink))
    byte_time, compute = settings.byte_time(), settings.compute_time
    return np.array([math.ceil(round((n * byte_time + compute) / h, 9)) for n in range(most + 1)], dtype=np.int64)


def most_in_flight(link, n_ts, h):
    """The most commands a free-running link can have on the wire at once."""
    if link.settings.mode != "free-running":
        return 0
    return int(delay_ticks(link, h).max()) // n_ts + 2


def not_covered(plant, controller, target, profile, link, n_ts, h):
    """Why the native loop does not fly this run ('' when it does)."""
    if not all(isinstance(instance, FmuInstance) for instance in (plant, controller)):
        return "an FMU instance wrapped in Python (e.g. a test's spy) is driven from Python"
    if type(target) is not FmuTarget:
        return "a board's exchange (--target) is a conversation with the board in Python"
    if profile:
        return "a profiled run times each FMU call from Python"
    if link is not None and most_in_flight(link, n_ts, h) > MAX_IN_FLIGHT:
        return _too_many_in_flight(link)
    return ""


def _too_many_in_flight(link):
    return (f"a free-running delay of {link.nominal_delay():.3g} s keeps more than {MAX_IN_FLIGHT} commands on the "
            "wire, more than the native loop holds")


def _lacks_variables(port):
    return isinstance(port, LoopPort) and len(port._missing) > 0


def _value_references(port):
    """The FMU's value references of a port (a LoopPort with nothing missing is one Port)."""
    return port._fmu.vr if isinstance(port, LoopPort) else port.vr


class NativeSamples:
    """Flies blocks of samples in C. Made after the link's begin, with the master's pieces:
    p (master._Plant), the controller instance, the link, events (master._Events)."""

    def __init__(self, p, controller, link, events, Ts, h, n_ts, n_stop, n_samples, checks, sensor=None):
        self.lib, self.p, self.controller, self.link, self.h, self.Ts = library(), p, controller, link, h, Ts
        self.callback_error, self.fmu_time = None, 0.0   # fmu_time: a native run is not profiled
        f = self.flight = _Flight()
        f.plant, f.controller = self._fmu(p.plant), self._fmu(controller)
        plant_out = p.plant.port("q", "qd", "p_ee")
        ctrl_in, ctrl_out = controller.port("q", "qd", "q_r", "qd_r", "qdd_r"), controller.port("Gamma", "e")
        if _lacks_variables(ctrl_in) or _lacks_variables(ctrl_out):   # its ports supply them, in Python
            self.ports = ControllerPorts(controller)
            self._exchange = EXCHANGE(self._exchange_in_python)
            f.exchange, ctrl_in, ctrl_out = self._exchange, plant_out, plant_out   # (its own calls unused)
        self._keep = [_value_references(port) for port in (plant_out, p.gamma, p.delta, ctrl_in, ctrl_out)]
        (f.plant_out_vr, f.plant_gamma_vr, f.plant_delta_vr, f.ctrl_in_vr,
         f.ctrl_out_vr) = (ctypes.addressof(vr) for vr in self._keep)
        f.n_plant_out, f.n_delta, f.n_ctrl_in, f.n_ctrl_out = (len(vr) for vr in
                                                                (self._keep[0], self._keep[2], self._keep[3], self._keep[4]))
        f.n_up, f.n_down = link.uplink.n_values, link.downlink.n_values
        f.row_width, f.off_refs = REC_WIDTH, REC_REFS.start
        f.off_measured, f.off_ctrl_in, f.off_ctrl_out, f.off_received, f.off_applied = (
            offset // 8 for offset in (OFF_MEASURED, OFF_CTRL_IN, OFF_CTRL_OUT, OFF_RECEIVED, OFF_APPLIED))
        f.h, f.Ts, (f.max_tilt, f.max_position_error, f.check_every) = h, Ts, checks
        f.n_ts, f.n_stop, f.n_samples = n_ts, n_stop, n_samples
        f.free_running, f.faulty = events.applied is not None, link.uplink.faulty
        self._breakpoints(events)
        self._delays(link, h)
        for channel, side in ((link.uplink, "up"), (link.downlink, "down")):
            setattr(f, f"{side}_counters", ctypes.addressof(channel._counters))
            setattr(f, f"{side}_frame", ctypes.addressof(channel._frame))
            setattr(f, f"{side}_first_good", channel.first_good if channel.has_good else -1)
        self._send, self._lost = SEND(self._send_frame), LOST(self._is_lost)
        f.send, f.lost = self._send, self._lost
        f.bp, f.next_bp = events.bp, events.next_bp
        self.sensor = sensor
        if sensor is not None:
            f.sensed, f.off_sensed = 1, OFF_SENSED // 8
            f.resolution = sensor.resolution.ctypes.data
        if events.applied is not None:
            f.applied[:] = events.applied.tolist()

    @staticmethod
    def _fmu(instance):
        dll = instance.slave.dll
        return _Fmu(instance.component, *(ctypes.cast(raw_function(dll, name), _vp) for name in _CALLS))

    def _breakpoints(self, events):
        """The disturbance from each of the mission's breakpoints on, as _Events sets it."""
        f, mission = self.flight, events.mission
        self._bp_ticks = np.array(events.breakpoints, dtype=np.int64)
        self._bp_values = np.array([mission.disturbance(t * self.h) for t in events.breakpoints], dtype=float)
        f.n_breakpoints = len(self._bp_ticks)
        f.breakpoint_ticks, f.breakpoint_values = self._bp_ticks.ctypes.data, self._bp_values.ctypes.data

    def _delays(self, link, h):
        self._delay_ticks = delay_ticks(link, h)
        self.flight.n_delay, self.flight.delay_ticks = len(self._delay_ticks), self._delay_ticks.ctypes.data

    def _send_frame(self, direction, source, destination):
        try:
            return (self.link.uplink if direction == 0 else self.link.downlink).send_at(source, destination)
        except BaseException as e:   # noqa: BLE001 - handed back to the master once C has returned
            self.callback_error = e
            return -1

    def _exchange_in_python(self, row):
        try:
            self.ports.set_inputs(row + OFF_CTRL_IN)
            self.ports.get_outputs(row + OFF_CTRL_OUT)
            return 0
        except BaseException as e:   # noqa: BLE001 - an FmuError is raised again as the fmpy master raises it
            self.callback_error = e
            return -1

    def _is_lost(self):
        try:
            return 1 if self.link.lost(self.Ts) else 0
        except BaseException as e:   # noqa: BLE001
            self.callback_error = e
            return -1

    def fly(self, rec, first, stop, cursor):
        """Samples cursor.sample .. stop - 1 into rec (sample first in its first row); True when
        the stop time is reached. Raises what the fmpy master raises at the same place."""
        f = self.flight
        f.sample = cursor.sample
        if self.sensor is not None:   # this block's noise, drawn when the block began
            f.noise, f.noise_first = self.sensor.block.ctypes.data, first
        status = self.lib.native_fly(ctypes.byref(f), _vp(rec.ctypes.data), first, stop)
        cursor.sample, cursor.completed, cursor.tick, self.p.tick = f.sample, f.completed, f.tick, f.plant_tick
        cursor.max_delay = f.max_delay
        for channel, first_good in ((self.link.uplink, f.up_first_good), (self.link.downlink, f.down_first_good)):
            if first_good >= 0 and not channel.has_good:
                channel.has_good, channel.first_good = True, first_good
        if status == BLOCK_DONE:
            return False
        if status == FINISHED:
            return True
        if status == CHECK_FAILED:
            return cursor.check_failed()
        if status == FMU_ERROR:
            (self.p.plant if f.error_fmu == 0 else self.controller)._raise(_CALLS[f.error_call], f.error_status)
        if status == LINK_LOST:
            return cursor.link_lost()
        if status == CALLBACK_ERROR:
            raise self.callback_error
        raise RuntimeError(f"the native loop stopped at sample {f.sample}: "
                           + ("more commands in flight than it holds" if status == TOO_MANY_IN_FLIGHT
                              else f"a fault-free frame could not be made (status {status})"))
