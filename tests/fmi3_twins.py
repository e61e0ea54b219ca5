"""An FMU of either FMI version in fmpy behind one adapter (a variable by its declared name, an
array as a numpy array), and the paper mission's closed loop flown through it, so the FMI 2.0
FMUs and their FMI 3.0 twins run the same code (tests/test_fmi3_fmus.py)."""
import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Model, FMU2Slave
from fmpy.fmi3 import FMU3Model, FMU3Slave


class Twin:
    """One instance of an FMU (co-simulation, or Model Exchange with me=True)."""

    def __init__(self, path, name="instance", me=False, start=None):
        md = read_model_description(str(path))
        self.fmi3 = md.fmiVersion.startswith("3")
        interface = md.modelExchange if me else md.coSimulation
        cls = {(False, False): FMU2Slave, (False, True): FMU2Model,
               (True, False): FMU3Slave, (True, True): FMU3Model}[(self.fmi3, me)]
        self.variables = {v.name: v for v in md.modelVariables}
        self.fmu = cls(guid=md.guid, unzipDirectory=extract(str(path)),
                       modelIdentifier=interface.modelIdentifier, instanceName=name)
        self.fmu.instantiate()
        if self.fmi3:
            self.fmu.enterInitializationMode(startTime=0.0)
        else:
            self.fmu.setupExperiment(startTime=0.0)
            self.fmu.enterInitializationMode()
        for var, values in (start or {}).items():
            self.set(var, values)
        self.fmu.exitInitializationMode()

    def _scalars(self, name):
        """FMI 2.0: the value references of name's elements (name[1], name[2], ...), or name's."""
        if name in self.variables:
            return [self.variables[name].valueReference]
        out, i = [], 1
        while f"{name}[{i}]" in self.variables:
            out.append(self.variables[f"{name}[{i}]"].valueReference)
            i += 1
        return out

    def type_of(self, name):
        return self.variables[name].type if self.fmi3 else "Float64"

    def get(self, name):
        if not self.fmi3:
            return np.array(self.fmu.getReal(self._scalars(name)))
        v = self.variables[name]
        n = int(np.prod(v.shape)) if v.shape else 1
        getter = self.fmu.getFloat32 if v.type == "Float32" else self.fmu.getFloat64
        return np.array(getter([v.valueReference], n), dtype=np.float64)

    def set(self, name, values):
        values = [float(x) for x in np.atleast_1d(values)]
        if not self.fmi3:
            self.fmu.setReal(self._scalars(name), values)
        elif self.variables[name].type == "Float32":
            self.fmu.setFloat32([self.variables[name].valueReference], values)
        else:
            self.fmu.setFloat64([self.variables[name].valueReference], values)

    def step(self, t, h):
        self.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)

    def free(self):
        self.fmu.terminate()
        self.fmu.freeInstance()


def as_float32(x):
    """A value as the link carries it (docs/link.md#frame-format)."""
    return np.asarray(x, dtype=np.float32).astype(np.float64)


def closed_loop(mission, law, plant, stop_time, Ts=0.004, round_as_link=False):
    """mission -> law -> plant, lock-step at the law's period: per sample the law reads the
    plant's q, q' and the mission's reference, samples, and its Gamma drives the plant over
    the next period. round_as_link: round what crosses the link (q, q', Gamma) to float32, as
    the FMI 3.0 law's Float32 variables do. Returns the plant's q after each period, (n, 9)."""
    m, c, p = Twin(mission, "mission"), Twin(law, "law"), Twin(plant, "plant")
    rounded = as_float32 if round_as_link else np.asarray
    qs = []
    try:
        for k in range(int(round(stop_time / Ts))):
            t = k * Ts
            c.set("q", rounded(p.get("q")))
            c.set("qd", rounded(p.get("qd")))
            for name in ("q_r", "qd_r", "qdd_r"):
                c.set(name, m.get(name))
            c.step(t, Ts)
            p.set("Gamma", rounded(c.get("Gamma")))
            p.set("delta", m.get("delta"))
            p.step(t, Ts)
            m.step(t, Ts)
            qs.append(p.get("q"))
    finally:
        for fmu in (m, c, p):
            fmu.free()
    return np.array(qs)
