"""The four source FMUs link into one program (FMI 2.0, 2.1.1: FMI2_FUNCTION_PREFIX), and the
loop flown there matches the same loop flown through fmpy with the binaries."""
from pathlib import Path
import subprocess

import numpy as np
import pytest
from fmpy import extract

from c_harness import compile_fmu_sources, link_harness
from cosim import scenario
from cosim.loop.fmu_instance import FmuInstance

TS, SAMPLES = 0.004, 750          # 3 s of the paper mission
ORDER = ["mission", "hinf", "plant", "winf"]


def _first_vr(inst, base):
    return inst.variable(inst.names(base)[0]).valueReference


@pytest.fixture(scope="module")
def objects(fmus, tmp_path_factory):
    work = tmp_path_factory.mktemp("prefixed")
    return {name: compile_fmu_sources(fmus[name], work) for name in ORDER}


def test_every_global_symbol_of_the_sources_carries_its_prefix(objects):
    """Compiled with FMI2_FUNCTION_PREFIX=<id>_, no global symbol of any FMU's objects goes
    without its prefix (so none clashes with another FMU's or the importer's)."""
    for name in ORDER:
        out = subprocess.run(["nm", "-g", "--defined-only", *map(str, objects[name])], capture_output=True, text=True,
                             check=True).stdout
        symbols = [line.split()[-1] for line in out.splitlines() if len(line.split()) == 3]
        assert symbols and all(s.startswith(f"{name}_") for s in symbols), \
            [s for s in symbols if not s.startswith(f"{name}_")]
        assert f"{name}_fmi2DoStep" in symbols


def _python_loop(fmus, q0, unzip):
    """The same lock-step loop as tests/c/closed_loop.c, through fmpy and the FMUs' binaries."""
    with FmuInstance(fmus["mission"], unzip_dir=unzip) as m, FmuInstance(fmus["hinf"]) as c, \
            FmuInstance(fmus["plant"]) as p:
        m.initialize()
        c.initialize()
        p.initialize(q0=q0)
        x_port, ref_port, delta_port = p.port("q", "qd"), m.port("q_r", "qd_r", "qdd_r"), m.port("delta")
        ctrl_in, ctrl_out = c.port("q", "qd", "q_r", "qd_r", "qdd_r"), c.port("Gamma")
        gamma_in, delta_in = p.port("Gamma"), p.port("delta")
        rows = []
        for k in range(SAMPLES + 1):
            t = k * TS
            x = x_port.get().copy()
            refs, delta = ref_port.get().copy(), delta_port.get().copy()
            rows.append([t, *x])
            if k == SAMPLES:
                break
            ctrl_in.set(np.concatenate([x, refs]))
            gamma_in.set(ctrl_out.get())
            delta_in.set(delta)
            for inst in (m, c, p):
                inst.do_step(t, TS)
    return np.array(rows)


def test_closed_loop_in_one_program_matches_fmpy(fmus, objects, tmp_path):
    exe = link_harness("closed_loop.c", [o for n in ORDER for o in objects[n]], tmp_path)
    unzip = extract(str(fmus["mission"]), str(tmp_path / "mission_unzipped"))
    q0 = scenario.load("paper").q0
    with FmuInstance(fmus["plant"]) as p, FmuInstance(fmus["hinf"]) as c, \
            FmuInstance(fmus["mission"], unzip_dir=unzip) as m:
        guids = [inst.model_description.guid for inst in (m, c, p)]
        vrs = [_first_vr(p, "q"), _first_vr(p, "Gamma"), _first_vr(p, "delta"), _first_vr(p, "q0"),
               _first_vr(c, "q"), _first_vr(c, "Gamma"), _first_vr(m, "q_r"), _first_vr(m, "delta")]
    uri = (Path(unzip) / "resources").as_uri()
    proc = subprocess.run([str(exe), *guids, uri, str(TS), str(SAMPLES), *map(str, vrs)],
                          input=" ".join(repr(float(v)) for v in q0), capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr[-2000:]
    linked = np.loadtxt(proc.stdout.splitlines())[:, :19]     # t, q, qd (then Gamma and the references)
    python = _python_loop(fmus, q0, unzip)
    assert linked.shape == python.shape == (SAMPLES + 1, 19)
    # The same C, compiled with the same flags, on the same inputs: the two agree to round-off
    # (in practice to the bit); 1e-12 of the state's scale (1 m, 1 rad) leaves no room for a
    # real difference, which after 3 s of a closed loop would be orders of magnitude larger.
    assert np.max(np.abs(linked - python)) <= 1e-12
    assert np.ptp(linked[:, 1 + 3:1 + 6], axis=0).max() > 0.01   # the vehicle moved: a real flight
