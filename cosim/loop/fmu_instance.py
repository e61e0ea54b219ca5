"""One FMU instance on fmpy, addressed by variable name, with fast paths for the master.

fmpy's convenience calls build new ctypes arrays on every call; `Port` pre-allocates the
value-reference and value buffers once, so a set/get in the hot loop is one C call.
"""
import ctypes
import itertools
from pathlib import Path
import shutil
import weakref

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import (FMU2Model, FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, fmi2Real)
from fmpy.fmi1 import FMICallException

_LIBC = ctypes.CDLL(None)
_LIBC.calloc.restype = ctypes.c_void_p
_LIBC.calloc.argtypes = [ctypes.c_size_t, ctypes.c_size_t]
_LIBC.free.argtypes = [ctypes.c_void_p]
STATUS = ["OK", "WARNING", "DISCARD", "ERROR", "FATAL", "PENDING"]


FATAL = STATUS.index("FATAL")


class FmuError(RuntimeError):
    """An FMI call failed; carries the status and the FMU's log lines of that call.
    refuses_values: the FMU is one of ours, whose fmi2Error and fmi2Discard each refuse a value
    the flight made (and name it); a user's FMU may return them for any reason."""

    def __init__(self, function, status, messages, instance="", refuses_values=True):
        self.function, self.status, self.messages = function, status, list(messages)
        self.instance, self.refuses_values = instance, refuses_values
        # one line: the reason goes into one-line messages and a CSV's first line
        detail = "; ".join(" ".join(m.split()) for m in messages) if messages else "no log message"
        who = f"{instance}: " if instance else ""
        super().__init__(f"{who}{function} returned {STATUS[status] if 0 <= status < 6 else status}: {detail}")


# fmpy's logger proxy (it formats the C varargs) keeps a single, process-wide Python logger:
# the one registered last. So every instance registers the same router, and the router hands
# each message to the instance whose key the FMU passes back as componentEnvironment.
_INSTANCES = weakref.WeakValueDictionary()
_KEYS = itertools.count(1)


def _route(env, name, status, category, message):
    instance = _INSTANCES.get(env)
    if instance is not None:     # a message from an instance already gone has no one to go to
        instance._log(name, status, category, message)


_ROUTER = fmi2CallbackLoggerTYPE(_route)


def _element_names(md):
    return {v.name: v for v in md.modelVariables}


def raw_function(dll, name):
    """A fresh handle on an FMI function, without argtypes: the caller passes ready ctypes
    objects, which skips ctypes' per-call argument conversion (about 1.5 us a call)."""
    f = dll[name]
    f.restype = ctypes.c_int
    return f


class BufferedPort:
    """set and get through the port's own buffer, on its set_from and get_into (addresses)."""

    def set(self, values=None):
        """Set from the port's own buffer (after copying values into it)."""
        if values is not None:
            self.values[:] = values
        self.set_from(self.values.ctypes.data)

    def get(self):
        """Read into the port's own buffer, which is returned."""
        self.get_into(self.values.ctypes.data)
        return self.values


class Port(BufferedPort):
    """A fixed list of Real variables set or read together through pre-allocated buffers."""

    def __init__(self, instance, names):
        self.instance = instance
        self.names = list(names)
        self.n = len(self.names)
        self.vr = (ctypes.c_uint * self.n)(*[instance.variable(n).valueReference for n in self.names])
        self.values = np.zeros(self.n)
        self._component, self._count = ctypes.c_void_p(instance.component), ctypes.c_size_t(self.n)
        self._at = ctypes.c_void_p()
        self._set = raw_function(instance.slave.dll, "fmi2SetReal")
        self._get = raw_function(instance.slave.dll, "fmi2GetReal")

    def set_from(self, address):
        """fmi2SetReal from n doubles at a memory address (a row of the caller's record)."""
        self._at.value = address      # one pointer object, re-aimed: cheaper than a new one
        status = self._set(self._component, self.vr, self._count, self._at)
        if status > 1:
            self.instance._raise("fmi2SetReal", status)

    def get_into(self, address):
        """fmi2GetReal into n doubles at a memory address."""
        self._at.value = address
        status = self._get(self._component, self.vr, self._count, self._at)
        if status > 1:
            self.instance._raise("fmi2GetReal", status)


class FmuInstance:
    """Instantiate an FMU (co-simulation, or Model Exchange with interface="ModelExchange"),
    collect its log, set and get by name."""

    refuses_values = True   # see FmuError

    def __init__(self, fmu_path, instance_name=None, unzip_dir=None, logging_on=False, echo_log=False,
                 interface="CoSimulation"):
        self.path = Path(fmu_path)
        if not self.path.exists():
            raise FileNotFoundError(f"FMU not found: {self.path} (run 'python build.py')")
        self.model_description = read_model_description(str(self.path))
        md = self.model_description
        self._own_unzip = unzip_dir is None
        self.unzip_dir = unzip_dir or extract(str(self.path))
        self.variables = _element_names(md)
        self.messages = []
        self.echo_log = echo_log
        element = md.modelExchange if interface == "ModelExchange" else md.coSimulation
        if element is None:
            raise ValueError(f"{self.path.name} has no {interface} interface")
        self.name = instance_name or element.modelIdentifier
        kind = FMU2Model if interface == "ModelExchange" else FMU2Slave
        self.slave = kind(guid=md.guid, unzipDirectory=self.unzip_dir, modelIdentifier=element.modelIdentifier,
                          instanceName=self.name)
        self.n_states = len(md.derivatives)
        self._x = (fmi2Real * max(1, self.n_states))()
        self._z = (fmi2Real * max(1, md.numberOfEventIndicators))()
        self._key = next(_KEYS)
        _INSTANCES[self._key] = self
        self._callbacks = fmi2CallbackFunctions()
        self._callbacks.logger = _ROUTER
        self._callbacks.componentEnvironment = self._key
        self._callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(_LIBC.calloc)
        self._callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(_LIBC.free)
        try:
            from fmpy.logging import addLoggerProxy  # formats the C varargs for Python
            addLoggerProxy(ctypes.byref(self._callbacks))
        except Exception:  # pragma: no cover - fmpy without its logging helper
            pass
        self._raw_do_step = raw_function(self.slave.dll, "fmi2DoStep")
        self.component, self.fatal = None, False
        self.instantiate(logging_on)

    # -- log ---------------------------------------------------------------------------
    def _log(self, name, status, category, message):
        text = message.decode("utf-8", "replace")
        self.messages.append(text)
        if self.echo_log:
            print(f"[{STATUS[status]}] {name.decode()}: {text}")

    def _last_messages(self):
        return list(self.messages)[-3:]

    def _raise(self, function, status):
        if status >= FATAL:
            self.fatal = True
        raise FmuError(function, status, self._last_messages(), self.name, self.refuses_values)

    def _call(self, function, *args):
        try:
            return getattr(self.slave, function)(*args)
        except FMICallException as e:
            self._raise(e.function, e.status)

    # -- lifecycle -----------------------------------------------------------------------
    def instantiate(self, logging_on=False):
        try:
            self.slave.instantiate(callbacks=self._callbacks, loggingOn=logging_on)
        except Exception:
            if self._own_unzip:
                shutil.rmtree(self.unzip_dir, ignore_errors=True)
            raise FmuError("fmi2Instantiate", 3, self._last_messages(), self.name, self.refuses_values) from None
        self.component = self.slave.component

    def setup(self, start_time=0.0, **values):
        """setupExperiment, set values by name (arrays by base name), enter initialization."""
        self._call("setupExperiment", None, start_time)
        self.set(**values)
        self._call("enterInitializationMode")

    def initialize(self, start_time=0.0, **values):
        self.setup(start_time, **values)
        self._call("exitInitializationMode")

    def _do_step(self, component, t, h, no_set_prior):
        return self._raw_do_step(ctypes.c_void_p(component), ctypes.c_double(t), ctypes.c_double(h), no_set_prior)

    def do_step(self, t, h):
        status = self._do_step(self.component, t, h, 1)
        if status > 1:
            self._raise("fmi2DoStep", status)
        return status

    def terminate(self):
        self._call("terminate")

    # -- Model Exchange ------------------------------------------------------------------
    def enter_continuous_time_mode(self):
        """From event mode (after initialization or an event): the event iteration, which for
        an FMU without discrete states ends at once, then continuous-time mode."""
        while self._call("newDiscreteStates")[0]:
            pass
        self._call("enterContinuousTimeMode")

    def model_exchange_call(self, function, buffer, n):
        """One of the vector calls (fmi2SetContinuousStates, fmi2GetDerivatives, ...) on a
        buffer of n doubles; the status, as the FMU returned it (fmpy's own wrapper raises)."""
        return raw_function(self.slave.dll, function)(ctypes.c_void_p(self.component), buffer, ctypes.c_size_t(n))

    def set_states(self, x):
        self._x[:] = np.asarray(x, dtype=float)
        status = self.model_exchange_call("fmi2SetContinuousStates", self._x, self.n_states)
        if status > 1:
            self._raise("fmi2SetContinuousStates", status)

    def _vector(self, function, buffer, n):
        status = self.model_exchange_call(function, buffer, n)
        if status > 1:
            self._raise(function, status)
        return np.array(buffer[:n])

    def states(self):
        return self._vector("fmi2GetContinuousStates", self._x, self.n_states)

    def derivatives(self):
        return self._vector("fmi2GetDerivatives", self._x, self.n_states)

    def event_indicators(self):
        return self._vector("fmi2GetEventIndicators", self._z, self.model_description.numberOfEventIndicators)

    def free(self):
        """fmi2FreeInstance, except after fmi2Fatal: then no function of the FMU may be called
        (FMI 2.0, 2.1.3), so the instance and its library are left as they are (pythonfmu frees
        its Python objects twice if freed after a fatal exception)."""
        if self.component is not None and not self.fatal:
            self.slave.freeInstance()
        self.component = None
        if self._own_unzip:
            shutil.rmtree(self.unzip_dir, ignore_errors=True)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.free()

    # -- values by name ------------------------------------------------------------------
    def variable(self, name):
        try:
            return self.variables[name]
        except KeyError:
            raise KeyError(f"{self.path.name} has no variable {name!r}") from None

    def names(self, base):
        """Element names of an array variable (or the scalar itself)."""
        if base in self.variables:
            return [base]
        names = [n for n in self.variables if n.startswith(base + "[")]
        if not names:
            raise KeyError(f"{self.path.name} has no variable {base!r}")
        return sorted(names, key=lambda n: int(n[len(base) + 1:-1]))

    def set(self, **values):
        for base, value in values.items():
            names = self.names(base)
            value = np.atleast_1d(value)
            if len(value) != len(names):
                raise ValueError(f"{base}: {len(names)} values expected, got {len(value)}")
            v = self.variable(names[0])
            vrs = [self.variable(n).valueReference for n in names]
            if v.type == "Boolean":
                self._call("setBoolean", vrs, [bool(x) for x in value])
            else:
                self._call("setReal", vrs, [float(x) for x in value])

    def get(self, base):
        names = self.names(base)
        v = self.variable(names[0])
        vrs = [self.variable(n).valueReference for n in names]
        if v.type == "Boolean":
            return np.array(self._call("getBoolean", vrs), dtype=bool)
        return np.array(self._call("getReal", vrs))

    def port(self, *bases):
        return Port(self, [n for b in bases for n in self.names(b)])
