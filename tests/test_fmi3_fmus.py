"""The FMI 3.0 twins (docs/platforms.md#fmi-3): valid against the standard's schema and FMPy's
checks, exporting fmi3* only, and flying in FMPy's FMI 3.0 support as their FMI 2.0 FMUs do:
the plant bit for bit, a law as the FMI 2.0 law behind the link's float32 rounding, the closed
loop likewise; derivatives against finite differences, the adjoint against the forward one."""
import ctypes
import shutil
import subprocess
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy import fmi3 as fmpy_fmi3
from fmpy.fmi3 import FMU3Slave
from fmpy.validation import validate_fmu
from lxml import etree

from fmi3_twins import Twin, as_float32, closed_loop

from cosim.laws.registry import NAMES

SCHEMA = Path(__file__).resolve().parent / "fixtures" / "fmi3-schema"
ALL = ["plant", *NAMES, "mission"]
HOVER_GAMMA = [4.9, 4.9, 4.9, 4.9, 0.2, -0.1, 0.05]


def _schema(name):
    return etree.XMLSchema(etree.parse(str(SCHEMA / name)))


@pytest.mark.parametrize("name", ALL)
def test_description_and_build_description_validate_against_the_fmi3_schema(fmi3_fmus, name):
    with zipfile.ZipFile(fmi3_fmus[name]) as z:
        for member, xsd in [("modelDescription.xml", "fmi3ModelDescription.xsd"),
                            ("sources/buildDescription.xml", "fmi3BuildDescription.xsd")]:
            schema = _schema(xsd)
            assert schema.validate(etree.fromstring(z.read(member))), (member, schema.error_log)


def test_fmpy_validates_every_twin_and_reads_its_arrays(fmi3_fmus):
    for name in ALL:
        assert validate_fmu(str(fmi3_fmus[name])) == [], name
    md = read_model_description(str(fmi3_fmus["plant"]))
    q = next(v for v in md.modelVariables if v.name == "q")
    assert (md.fmiVersion, q.type, q.shape) == ("3.0", "Float64", (9,))
    assert md.numberOfContinuousStates == 18 and md.numberOfEventIndicators == 2
    law = {v.name: v for v in read_model_description(str(fmi3_fmus["hinf"])).modelVariables}
    assert [law[n].type for n in ("q", "qd", "Gamma", "e", "q_r")] == ["Float32"] * 3 + ["Float64"] * 2
    assert law["sample_clock"].type == "Clock"


def _binaries(fmu, tmp_path):
    with zipfile.ZipFile(fmu) as z:
        z.extractall(tmp_path)
    return {p.parent.name: p for p in (tmp_path / "binaries").glob("*/*")}


@pytest.mark.parametrize("name", ["plant", "hinf"])
def test_only_fmi3_functions_are_exported(fmi3_fmus, name, tmp_path):
    binaries = _binaries(fmi3_fmus[name], tmp_path)
    assert "x86_64-linux" in binaries
    out = subprocess.run(["nm", "-D", "--defined-only", str(binaries["x86_64-linux"])], capture_output=True,
                         text=True, check=True).stdout
    symbols = [line.split()[-1] for line in out.splitlines() if line.strip()]
    assert symbols and all(s.startswith("fmi3") for s in symbols), [s for s in symbols if not s.startswith("fmi3")]
    assert "fmi3DoStep" in symbols and "fmi3GetAdjointDerivative" in symbols
    objdump = shutil.which("x86_64-w64-mingw32-objdump")
    if "x86_64-windows" in binaries and objdump:
        table = subprocess.run([objdump, "-p", str(binaries["x86_64-windows"])], capture_output=True, text=True,
                               check=True).stdout
        names = table[table.find("[Ordinal/Name Pointer] Table"):].splitlines()[1:]
        exported = [line.split()[-1] for line in names if line.strip().startswith("[")]
        assert exported and all(s.startswith("fmi3") for s in exported)


def _drive_plant(path, steps=300, name="plant"):
    """The plant under a varying command and disturbance, 1 ms steps; q, qd, p_ee after each."""
    p = Twin(path, name)
    out = []
    try:
        for k in range(steps):
            p.set("Gamma", np.array(HOVER_GAMMA) + 0.3 * np.sin(0.05 * k + np.arange(7)))
            p.set("delta", 0.1 * np.cos(0.03 * k + np.arange(9)))
            p.step(k * 1e-3, 1e-3)
            out.append(np.concatenate([p.get("q"), p.get("qd"), p.get("p_ee")]))
    finally:
        p.free()
    return np.array(out)


def test_plant_co_simulation_is_bit_identical_to_fmi2(fmus, fmi3_fmus):
    fmi2, fmi3 = _drive_plant(fmus["plant"]), _drive_plant(fmi3_fmus["plant"])
    assert np.ptp(fmi2[:, 5]) > 1e-3        # it moved
    assert np.array_equal(fmi2, fmi3)


def test_two_instances_in_one_process_do_not_interfere(fmi3_fmus):
    alone = _drive_plant(fmi3_fmus["plant"], 50)
    a, b = Twin(fmi3_fmus["plant"], "a"), Twin(fmi3_fmus["plant"], "b")
    got = []
    try:
        for k in range(50):
            b.set("Gamma", [9.0] * 4 + [1.0, 1.0, 1.0])     # the other one does something else
            a.set("Gamma", np.array(HOVER_GAMMA) + 0.3 * np.sin(0.05 * k + np.arange(7)))
            a.set("delta", 0.1 * np.cos(0.03 * k + np.arange(9)))
            b.step(k * 1e-3, 1e-3)
            a.step(k * 1e-3, 1e-3)
            got.append(np.concatenate([a.get("q"), a.get("qd"), a.get("p_ee")]))
    finally:
        a.free()
        b.free()
    assert np.array_equal(np.array(got), alone)


def _law_inputs(k):
    """A measurement and reference near the hover, different at every sample k."""
    rng = np.random.default_rng(k)
    q = np.array([0, 0, 0, 0, 0, 1.0, 0.4, -0.3, 0.2]) + 0.05 * rng.standard_normal(9)
    return {"q": q, "qd": 0.1 * rng.standard_normal(9), "q_r": np.array([0, 0.1, 0, 1.0, 0.4, -0.3, 0.2]),
            "qd_r": 0.05 * rng.standard_normal(7), "qdd_r": 0.05 * rng.standard_normal(7)}


@pytest.mark.parametrize("law", NAMES)
def test_law_twin_is_the_fmi2_law_behind_the_link(fmus, fmi3_fmus, law):
    """Given the same float32 measurement, Gamma is the FMI 2.0 law's rounded to float32, bit
    for bit; against the unrounded measurement it is within 1e-4 of |Gamma|."""
    two, rounded, three = Twin(fmus[law], "2"), Twin(fmus[law], "2r"), Twin(fmi3_fmus[law], "3")
    Ts = 0.004
    worst = 0.0
    try:
        for k in range(25):
            inputs = _law_inputs(k)
            for name, value in inputs.items():
                two.set(name, value)
                rounded.set(name, as_float32(value) if name in ("q", "qd") else value)
                three.set(name, value)
            for fmu in (two, rounded, three):
                fmu.step(k * Ts, Ts)
            gamma3 = three.get("Gamma")
            assert np.array_equal(gamma3, as_float32(rounded.get("Gamma"))), k
            assert np.array_equal(three.get("e"), rounded.get("e")), k
            gamma2 = two.get("Gamma")
            worst = max(worst, float(np.max(np.abs(gamma3 - gamma2) / np.maximum(np.abs(gamma2), 1.0))))
    finally:
        for fmu in (two, rounded, three):
            fmu.free()
    assert worst < 1e-4, worst
    print(f"{law}: FMI 3.0 Gamma vs the unrounded FMI 2.0 law: {worst:.2e} of max(|Gamma|, 1)")


def test_closed_loop_in_fmi3_equals_fmi2(fmus, fmi3_fmus):
    """The first second of the paper mission, mission -> hinf -> plant at Ts."""
    fmi3 = closed_loop(fmi3_fmus["mission"], fmi3_fmus["hinf"], fmi3_fmus["plant"], 1.0)
    behind_link = closed_loop(fmus["mission"], fmus["hinf"], fmus["plant"], 1.0, round_as_link=True)
    doubles = closed_loop(fmus["mission"], fmus["hinf"], fmus["plant"], 1.0)
    assert np.ptp(doubles[:, 5]) > 0.1                  # it flew
    assert np.array_equal(fmi3, behind_link)
    assert np.max(np.abs(fmi3 - doubles)) < 1e-6, np.max(np.abs(fmi3 - doubles))


def test_plant_model_exchange_under_fmpy_equals_fmi2(fmus, fmi3_fmus):
    kwargs = dict(fmi_type="ModelExchange", stop_time=0.5, output_interval=0.01, relative_tolerance=1e-8)
    # A fall from 0.3 m onto the floor (tests/test_plant_model_exchange_floor.py holds the others)
    fmi2 = simulate_fmu(str(fmus["plant"]), output=[f"q[{i}]" for i in range(1, 10)],
                        start_values={"q0[6]": 0.3}, **kwargs)
    fmi3 = simulate_fmu(str(fmi3_fmus["plant"]), output=["q"], start_values={"q0": [0.0] * 5 + [0.3] + [0.0] * 3},
                        **kwargs)
    q2 = np.column_stack([fmi2[f"q[{i}]"] for i in range(1, 10)])
    assert q2.shape == fmi3["q"].shape and q2[0, 5] == 0.3 and -0.05 < q2[-1, 5] < 0     # fell, landed
    assert np.array_equal(q2, fmi3["q"])


class _Model:
    """The plant's FMI 3.0 Model Exchange interface on raw calls, in continuous-time mode."""

    def __init__(self, path):
        from fmpy.fmi3 import FMU3Model
        md = read_model_description(str(path))
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.fmu = FMU3Model(guid=md.guid, unzipDirectory=extract(str(path)),
                             modelIdentifier=md.modelExchange.modelIdentifier, instanceName="me")
        self.fmu.instantiate()
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()
        self.fmu.updateDiscreteStates()
        self.fmu.enterContinuousTimeMode()

    def set(self, name, values):
        self.fmu.setFloat64([self.vr[name]], list(values))

    def get(self, name, n):
        return np.array(self.fmu.getFloat64([self.vr[name]], n))

    def free(self):
        self.fmu.terminate()
        self.fmu.freeInstance()


def test_model_exchange_derivatives_match_finite_differences_and_the_adjoint_is_their_transpose(fmi3_fmus):
    m = _Model(fmi3_fmus["plant"])
    try:
        x = np.concatenate([[0.05, -0.04, 0.3, 0.1, 0.2, 1.0, 0.4, -0.3, 0.2], 0.1 * np.ones(9)])
        m.fmu.setContinuousStates((ctypes.c_double * len(x))(*x), len(x))
        gamma = np.array(HOVER_GAMMA)
        m.set("Gamma", gamma)
        vr_qdd, vr_gamma = m.vr["qdd"], m.vr["Gamma"]
        forward = np.column_stack([m.fmu.getDirectionalDerivative([vr_qdd], [vr_gamma], list(np.eye(7)[j]), 9)
                                   for j in range(7)])                       # 9 x 7
        h = 1e-6
        fd = np.zeros((9, 7))
        for j in range(7):
            for sign in (1, -1):
                m.set("Gamma", gamma + sign * h * np.eye(7)[j])
                fd[:, j] += sign * m.get("qdd", 9) / (2 * h)
        m.set("Gamma", gamma)
        assert np.max(np.abs(forward)) > 0.1
        assert np.allclose(forward, fd, rtol=1e-6, atol=1e-6), np.max(np.abs(forward - fd))
        # The adjoint over two knowns, Gamma and q, against the forward Jacobian's transpose.
        seed = np.linspace(-1, 1, 9)
        adjoint = np.array(m.fmu.getAdjointDerivative([vr_qdd], [vr_gamma, m.vr["q"]], list(seed), 16))
        dq = np.column_stack([m.fmu.getDirectionalDerivative([vr_qdd], [m.vr["q"]], list(np.eye(9)[j]), 9)
                              for j in range(9)])
        expected = np.concatenate([forward.T @ seed, dq.T @ seed])
        assert np.allclose(adjoint, expected, rtol=1e-13, atol=1e-13)
    finally:
        m.free()


def test_law_adjoint_is_the_transposed_forward_derivative(fmi3_fmus):
    law = Twin(fmi3_fmus["hinf"], "law")
    try:
        for name, value in _law_inputs(0).items():
            law.set(name, value)
        vr = {n: law.variables[n].valueReference for n in ("Gamma", "q", "qd")}
        forward = np.column_stack([law.fmu.getDirectionalDerivative([vr["Gamma"]], [vr["q"]], list(np.eye(9)[j]), 7)
                                   for j in range(9)])
        seed = np.array([1.0, -2.0, 0.5, 0.0, 3.0, -1.0, 0.25])
        adjoint = np.array(law.fmu.getAdjointDerivative([vr["Gamma"]], [vr["q"]], list(seed), 9))
        assert np.max(np.abs(forward)) > 1.0
        assert np.allclose(adjoint, forward.T @ seed, rtol=1e-13, atol=1e-12)
    finally:
        law.free()


def _raw_slave(path, messages, event_mode=False):
    md = read_model_description(str(path))
    fmu = FMU3Slave(guid=md.guid, unzipDirectory=extract(str(path)), modelIdentifier=md.coSimulation.modelIdentifier,
                    instanceName="hostile")

    def log(env, status, category, message):
        messages.append(message.decode())
    fmu.instantiate(logMessage=log, eventModeUsed=event_mode)
    return fmu, {v.name: v.valueReference for v in md.modelVariables}


def test_illegal_calls_return_fmi3_error_and_log_why(fmi3_fmus):
    messages = []
    with pytest.raises(Exception):
        _raw_slave(fmi3_fmus["hinf"], messages, event_mode=True)
    assert any("eventModeUsed is true" in m for m in messages), messages
    cases = [
        (lambda f, vr: f.getFloat32([vr["Ts"]], 1), "is a Float64 variable, not Float32"),
        (lambda f, vr: f.setFloat64([vr["q_r"]], [0.0] * 6), "have 7 elements"),
        (lambda f, vr: f.getFloat64([999], 1), "value reference 999 is not a variable"),
        (lambda f, vr: f.doStep(0.0, 0.004), "fmi3DoStep: fmi2DoStep: illegal call sequence"),
        (lambda f, vr: f.setFloat64([vr["Ts"]], [-1.0]), "fmi3SetFloat64: fmi2SetReal: Ts = -1 refused"),
        (lambda f, vr: f.enterStepMode(), "fmi3EnterStepMode: not provided"),
        (lambda f, vr: f.setClock([vr["sample_clock"]], [True]), "has no event mode"),
    ]
    for call, why in cases:
        messages.clear()
        fmu, vr = _raw_slave(fmi3_fmus["hinf"], messages)
        try:
            with pytest.raises(FMICallException) as raised:
                call(fmu, vr)
            assert "error" in str(raised.value), why
            assert any(why in m for m in messages), (why, messages)
        finally:
            fmu.freeInstance()


def test_sample_clock_interval_is_ts(fmi3_fmus):
    messages = []
    fmu, vr = _raw_slave(fmi3_fmus["lqr"], messages)
    try:
        fmu.setFloat64([vr["Ts"]], [0.002])
        fmu.enterInitializationMode()
        intervals = (ctypes.c_double * 1)()
        qualifiers = (ctypes.c_int * 1)()
        status = fmu.dll.fmi3GetIntervalDecimal(ctypes.c_void_p(fmu.component),
                                                (ctypes.c_uint32 * 1)(vr["sample_clock"]), ctypes.c_size_t(1),
                                                intervals, qualifiers)
        assert (status, intervals[0], qualifiers[0]) == (0, 0.002, 2)     # fmi3OK, Ts, fmi3IntervalChanged
    finally:
        fmu.freeInstance()



def test_build_command_builds_the_twins_on_request_only(fmus, monkeypatch, capsys):
    """`build` stays FMI 2.0 only; `--fmi-version 3` builds the twins of the FMUs it built and
    prints their paths (the twins' build itself: the fixture's, above)."""
    import cosim.artifacts
    from cosim.cli import main
    asked = []

    def twins(fmi2_paths, force=False, log=None):
        asked.append(dict(fmi2_paths))
        return {name: Path(path).parent / "fmi3" / Path(path).name for name, path in fmi2_paths.items()}
    monkeypatch.setattr(cosim.artifacts, "fmi3_twins", twins)
    assert main(["build", "plant", "--quiet"]) == 0
    assert capsys.readouterr().out.split() == [str(fmus["plant"])] and asked == []
    assert main(["build", "plant", "--quiet", "--fmi-version", "3"]) == 0
    assert capsys.readouterr().out.split() == [str(fmus["plant"].parent / "fmi3" / "plant.fmu")]
    assert asked == [{"plant": fmus["plant"]}]


def test_build_refuses_fmi3_twins_of_a_solve_variant(capsys):
    from cosim.cli import main
    from cosim.exit_codes import EXIT_BAD_INPUT
    assert main(["build", "hinf", "--fmi-version", "3", "--solve", "qr"]) == EXIT_BAD_INPUT
    assert "--fmi-version 3 builds the default solve's FMUs only" in capsys.readouterr().err


def _raw_status(fmu, function, *args):
    """The status of one fmi3 function called on the instance, without FMPy's checks."""
    return getattr(fmu.dll, function)(ctypes.c_void_p(fmu.component), *args)


def _vrs(*vrs):
    return (ctypes.c_uint32 * len(vrs))(*vrs), ctypes.c_size_t(len(vrs))


def test_a_law_command_beyond_float32_s_range_is_refused_not_returned_as_inf_and_ok(fmi3_fmus):
    """q, qd at 3e38 (Float32's largest): the law's double command exceeds FLT_MAX, which C's
    (float) conversion leaves undefined (x86: inf, with fmi3OK)."""
    messages = []
    fmu, vr = _raw_slave(fmi3_fmus["hinf"], messages)
    try:
        fmu.enterInitializationMode()
        fmu.setFloat32([vr["q"]], [3e38] * 9)
        fmu.setFloat32([vr["qd"]], [3e38] * 9)
        fmu.exitInitializationMode()
        fmu.doStep(0.0, 0.004)
        assert np.max(np.abs(fmu.getFloat64([vr["e"]], 7))) > 1e38     # the double side: finite
        gamma = (ctypes.c_float * 7)(*[7.0] * 7)
        assert _raw_status(fmu, "fmi3GetFloat32", *_vrs(vr["Gamma"]), gamma, ctypes.c_size_t(7)) == 3
        assert any("fmi3GetFloat32: Gamma[" in m and "beyond Float32's range" in m for m in messages), messages
        assert list(gamma) == [7.0] * 7
    finally:
        fmu.freeInstance()


def test_an_adjoint_asked_for_no_sensitivity_is_refused_where_none_is_provided(fmi3_fmus):
    """The plant's co-simulation provides no adjoint: refused for an empty list of knowns too,
    as for a full one (it returned fmi3OK)."""
    messages = []
    fmu, vr = _raw_slave(fmi3_fmus["plant"], messages)
    try:
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        seed = (ctypes.c_double * 18)(*[1.0] * 18)
        status = _raw_status(fmu, "fmi3GetAdjointDerivative", *_vrs(vr["q"], vr["qd"]), None, ctypes.c_size_t(0),
                             seed, ctypes.c_size_t(18), None, ctypes.c_size_t(0))
        assert status == 3
        assert any("not provided in co-simulation" in m for m in messages), messages
    finally:
        fmu.freeInstance()


@pytest.mark.parametrize("name, getter", [("plant", "fmi3GetFloat64"), ("hinf", "fmi3GetFloat32"),
                                          ("hinf", "fmi3GetBoolean")])
def test_an_empty_get_before_initialization_is_refused_as_a_list_is(fmi3_fmus, name, getter):
    """Before initialization mode nothing may be read (FMI 3.0 and the FMI 2.0 layer): an empty
    list is no exception (fmi3GetFloat64 and fmi3GetFloat32 returned fmi3OK there)."""
    messages = []
    fmu, _ = _raw_slave(fmi3_fmus[name], messages)
    try:
        assert _raw_status(fmu, getter, None, ctypes.c_size_t(0), None, ctypes.c_size_t(0)) == 3
        assert any("illegal call sequence" in m for m in messages), messages
    finally:
        fmu.freeInstance()


@pytest.mark.parametrize("function", ["fmi3GetInt32", "fmi3GetUInt64", "fmi3GetString", "fmi3GetBinary",
                                      "fmi3SetInt32", "fmi3SetString", "fmi3SetBinary"])
def test_an_empty_call_of_a_type_without_variables_is_refused_in_a_state_that_forbids_it(fmi3_fmus, function):
    """A getter before initialization, a setter after fmi3Terminate: refused as a list would be
    (they returned fmi3OK in any state)."""
    messages = []
    fmu, _ = _raw_slave(fmi3_fmus["hinf"], messages)
    try:
        if "Set" in function:
            fmu.enterInitializationMode()
            fmu.exitInitializationMode()
            fmu.terminate()
        sizes = (None,) if function.endswith("Binary") else ()     # the Binary functions' valueSizes
        assert _raw_status(fmu, function, None, ctypes.c_size_t(0), *sizes, None, ctypes.c_size_t(0)) == 3
        assert any("illegal call sequence" in m for m in messages), messages
    finally:
        fmu.freeInstance()


def test_the_clock_interval_is_refused_before_initialization_for_an_empty_list_too(fmi3_fmus):
    messages = []
    fmu, _ = _raw_slave(fmi3_fmus["lqr"], messages)
    try:
        assert _raw_status(fmu, "fmi3GetIntervalDecimal", None, ctypes.c_size_t(0), None, None) == 3
        assert any("known from initialization mode on" in m for m in messages), messages
    finally:
        fmu.freeInstance()


def _element_units(md2, base):
    """The FMI 2.0 description's units of base[1], base[2], ... (or of the scalar base)."""
    variables = {v.name: v for v in md2.modelVariables}
    names = [base] if base in variables else [f"{base}[{i}]" for i in range(1, 1000) if f"{base}[{i}]" in variables]
    return [variables[n].unit or (variables[n].declaredType.unit if variables[n].declaredType else None) for n in names]


@pytest.mark.parametrize("name", ALL)
def test_every_twin_variable_has_the_units_of_its_fmi2_elements(fmus, fmi3_fmus, name):
    """FMI 3.0 gives an array one unit: the twin declares it where its FMI 2.0 elements share
    one, and none where they differ (q: rad and m), the elements' units in the description in
    order. Read against the FMI 2.0 description, which another generator writes element by
    element; neither the schema nor FMPy would refuse a wrong unit."""
    md2, md3 = read_model_description(str(fmus[name])), read_model_description(str(fmi3_fmus[name]))
    mixed = 0
    for v in md3.modelVariables:
        if v.type not in ("Float64", "Float32") or v.causality == "independent" or v.name == "event_indicators":
            continue        # FMI 2.0 has no variable for the event indicators (fmi2GetEventIndicators)
        units = _element_units(md2, v.name)
        assert units, v.name
        if len(set(units)) == 1:
            assert v.unit == units[0], (v.name, v.unit, units)
        else:
            mixed += 1
            assert v.unit is None, (v.name, v.unit, units)
            assert v.description.endswith(f"(units by element: {', '.join(u or '1' for u in units)})"), v.name
    assert mixed >= {"plant": 6}.get(name, 0)       # Gamma, delta, q, qd, q0, qd0 (and qdd) in the plant


@pytest.mark.parametrize("name, h", [("plant", 1e-3), ("plant", 0.0105), ("hinf", 0.004), ("mission", 0.002)])
def test_do_step_reports_its_end_as_the_last_successful_time(fmi3_fmus, name, h):
    """fmi3DoStep's lastSuccessfulTime is where the step ended, step after step, with no event,
    no termination and no early return (the twins sample inside the step)."""
    twin = Twin(fmi3_fmus[name], start={"Gamma": HOVER_GAMMA} if name == "plant" else None)
    try:
        for k in range(5):
            t = k * h
            event, terminate, early, last = twin.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
            assert (event, terminate, early) == (False, False, False)
            assert last == t + h, (k, last, t + h)
    finally:
        twin.free()


def test_a_discarded_step_reports_the_time_of_the_state_it_kept(fmi3_fmus):
    """A command so large that the state overflows within a 10-ms step (ten RK4 steps of 1 ms;
    1e20 N on one rotor: at the second): fmi3Discard, and lastSuccessfulTime is the last RK4
    step's end whose state was finite, inside the step and on the 1-ms grid, and the state there
    is finite."""
    twin = Twin(fmi3_fmus["plant"], start={"Gamma": [1e20] + [0.0] * 6})
    try:
        fmu = twin.fmu
        flags = [fmpy_fmi3.fmi3Boolean() for _ in range(3)]
        last = fmpy_fmi3.fmi3Float64()
        status = fmu.dll.fmi3DoStep(fmu.component, ctypes.c_double(0.0), ctypes.c_double(0.01),
                                    fmpy_fmi3.fmi3Boolean(True), *map(ctypes.byref, flags), ctypes.byref(last))
        assert status == 2, status                                   # fmi3Discard
        assert 0 < last.value < 0.01
        assert abs(last.value * 1000 - round(last.value * 1000)) < 1e-9
        q = np.array(fmu.getFloat64([twin.variables["q"].valueReference], 9))
        assert np.all(np.isfinite(q)) and np.abs(q).max() > 1e6      # it did move, up to the last finite state
    finally:
        twin.free()
