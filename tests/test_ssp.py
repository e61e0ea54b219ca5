"""The exported SSP loop in four other importers, against ours in the same configuration.

fmpy.ssp, libcosim, Ecos and the FMU container fmu-manipulation-toolbox builds from the SSP all
step the loop Jacobi-style (every FMU on the inputs of the previous step's end) with direct
float64 connections; fmpy.ssp starts every connection at 0, the three others first pass outputs
to inputs in initialization mode. Our master in those configurations is cosim/exports/jacobi.py
(our lock-step master proper is Gauss-Seidel with the float32 link, which no SSP connection can
express). Each importer gets the scenario's start values the one way it reads them
(docs/platforms.md#other-importers): libcosim from the components' bindings with no argument,
Ecos from the set named after the scenario, fmpy.ssp from resources/scenario.ssv as its
parameter_set, the container from the same file as start values it keeps. Same FMUs, same
call sequence: the only difference left is how each forms the time arguments (fmpy.ssp and
Ecos add steps up, libcosim counts nanoseconds), so the outputs agree to round-off (measured
over 10 s with W-infinity, in q: 1.8e-13 fmpy.ssp, 1.4e-13 libcosim, 1.8e-13 Ecos, 0 the
container; fmpy.ssp's row times are 1.0e-12 off); the
tolerance, 1e-9 on positions (m) and angles (rad) over 10 s, leaves room for that and is
millions of times smaller than the effect of the initialization convention alone (zeros
against propagation: 3.8e-3 over the 10 s), let alone of a start value left out (W-infinity
diverges)."""
from pathlib import Path
import zipfile

import numpy as np
import pytest

from cosim import scenario
from cosim.exports.jacobi import run_jacobi
from cosim.exports.ssp import SspExportError, export_ssp
from other_masters import container_run, ecos_ssp, fmpy_ssp, fmu_container, libcosim_ssp

H, SECONDS, TOL = 1e-3, 10.0, 1e-9


@pytest.fixture(scope="module")
def paper():
    s = scenario.load("paper")
    s.stop_time = SECONDS
    return s


@pytest.fixture(scope="module")
def exported(fmus, paper, tmp_path_factory):
    folder = tmp_path_factory.mktemp("ssp")
    return {c: export_ssp(paper, c, folder / f"paper-{c}.ssp", fmus) for c in ("hinf", "winf")}


def test_export_holds_the_loop_its_fmus_and_the_scenario_ssv(fmus, exported):
    from fmpy.ssp.ssd import read_ssd, read_ssv
    with zipfile.ZipFile(exported["winf"]) as z:
        assert sorted(z.namelist()) == ["SystemStructure.ssd", "resources/mission.fmu", "resources/plant.fmu",
                                        "resources/scenario.ssv", "resources/winf.fmu"]
        for name in ("plant", "winf"):      # the build's FMUs as they are: the start values are beside them
            assert z.read(f"resources/{name}.fmu") == Path(fmus[name]).read_bytes(), name
    ssd = read_ssd(str(exported["winf"]))        # validated against the SSP 1.0 schemas, the .ssv too
    names = {e.name: e for e in ssd.system.elements}
    assert set(names) == {"mission", "winf", "plant"}
    sets = [v for b in names["plant"].parameterBindings for v in b.parameterValues]
    assert [v.name for v in sets] == ["paper"]          # the name Ecos is told
    bound = {p.name: p.value for p in sets[0].parameters}
    assert float(bound["q0[4]"]) == 0.5 and float(bound["m_l[1]"]) == pytest.approx(0.2 / 3)
    assert [b.source for b in ssd.system.parameterBindings] == ["resources/scenario.ssv"]
    scenario_set = {p.name: p.value for p in read_ssv(str(exported["winf"]), resource="resources/scenario.ssv").parameters}
    winf_set = {p.name: p.value for b in names["winf"].parameterBindings for v in b.parameterValues for p in v.parameters}
    # the same values, named component.variable: every component's, nothing else
    assert scenario_set == {**{f"plant.{k}": v for k, v in bound.items()}, **{f"winf.{k}": v for k, v in winf_set.items()}}
    ends = {(c.startElement, c.startConnector, c.endElement, c.endConnector) for c in ssd.system.connections}
    assert ("winf", "Gamma[3]", "plant", "Gamma[3]") in ends and ("plant", "qd[9]", "winf", "qd[9]") in ends
    assert ("mission", "delta[6]", "plant", "delta[6]") in ends


def ours(fmus, paper, controller, initial):
    mission_fmus = {**fmus, "mission": fmus["mission"]}
    return run_jacobi(mission_fmus, paper, controller, H, SECONDS, initial=initial)


@pytest.mark.parametrize("controller", ["winf"])     # H-infinity adds nothing new in fmpy.ssp: measured 1.0e-12 too
def test_fmpy_ssp_runs_the_exported_loop_as_our_master_does(fmus, paper, exported, controller):
    theirs = fmpy_ssp(exported[controller], SECONDS, H, ("plant", "q"))
    mine = ours(fmus, paper, controller, "zeros")
    assert theirs.shape == mine.shape
    assert np.max(np.abs(theirs - mine)) < TOL
    assert mine[-1, 6] == pytest.approx(1.0, abs=0.05)    # it climbed to the 1-m hold


@pytest.mark.parametrize("controller", ["hinf", "winf"])
def test_libcosim_runs_the_exported_loop_as_our_master_does(fmus, paper, exported, controller):
    theirs = libcosim_ssp(exported[controller], SECONDS, H, ("plant", "q"))
    mine = ours(fmus, paper, controller, "propagated")
    assert theirs.shape == mine.shape
    assert np.max(np.abs(theirs - mine)) < TOL
    zeros = ours(fmus, paper, controller, "zeros")
    assert np.max(np.abs(theirs - zeros)) > 1e4 * TOL     # the configurations are really different


def test_ecos_flies_the_exported_loop_with_the_scenario_s_parameter_set(fmus, paper, exported):
    pytest.importorskip("ecospy", reason="the test extra (pip install -e '.[test]') has ecospy")
    theirs = ecos_ssp(exported["winf"], SECONDS, H, ("plant", "q"), parameter_set=paper.name)
    mine = ours(fmus, paper, "winf", "propagated")
    assert theirs.shape == mine.shape
    assert np.max(np.abs(theirs - mine)) < TOL


def test_ecos_applies_no_binding_unless_told_the_set_s_name(paper, exported):
    """Why the documented call names the set: without it Ecos flies the FMUs' own defaults."""
    pytest.importorskip("ecospy", reason="the test extra (pip install -e '.[test]') has ecospy")
    short = 0.5
    named = ecos_ssp(exported["winf"], short, H, ("plant", "q"), parameter_set=paper.name)
    unnamed = ecos_ssp(exported["winf"], short, H, ("plant", "q"), parameter_set=None)
    assert not np.allclose(unnamed, named, rtol=0, atol=1e-3)


def test_fmu_container_built_from_the_export_flies_our_loop(fmus, paper, exported, tmp_path):
    pytest.importorskip("fmu_manipulation_toolbox", reason="the test extra (pip install -e '.[test]') has it")
    container = fmu_container(exported["winf"], H, ("plant", "q"), tmp_path)
    names = [f"q[{i}]" for i in range(1, 10)]
    theirs = container_run(container, SECONDS, H, names)
    mine = ours(fmus, paper, "winf", "propagated")
    assert theirs.shape == mine.shape
    assert np.max(np.abs(theirs - mine)) < TOL


def test_fmpy_ssp_turns_every_boolean_text_true():
    """Why docs/platforms.md#other-importers warns that ground_contact = false cannot reach the
    plant through fmpy.ssp: it compares the parameter's text with 0.0."""
    from fmpy.ssp.simulation import set_value

    class Fmu:
        def setBoolean(self, references, values):
            self.values = values

    class Variable:
        type, valueReference = "Boolean", 0

    class Component:
        variables, fmu = {"ground_contact": Variable()}, Fmu()

    for text in ("false", "0", "true"):
        set_value(Component, "ground_contact", text)
        assert Component.fmu.values == [True], text


def test_free_running_scenario_is_refused(paper, fmus, tmp_path):
    import copy
    s = copy.deepcopy(paper)
    s.link.mode = "free-running"
    with pytest.raises(SspExportError, match=r"free-running link \(delay 10\.549 ms = 10\.549 steps of 1 ms, "
                                             r"not a whole number\)"):
        export_ssp(s, "winf", tmp_path / "x.ssp", fmus)
    s.link.mode, s.link.drop_rate = "lock-step", 0.01
    with pytest.raises(SspExportError, match="link faults"):
        export_ssp(s, "winf", tmp_path / "x.ssp", fmus)
    assert not (tmp_path / "x.ssp").exists()


def test_cli_export_ssp(tmp_path, capsys):
    from cosim.cli import main
    assert main(["export-ssp", "paper", "--controller", "hinf", "--out", str(tmp_path / "loop.ssp")]) == 0
    assert zipfile.is_zipfile(tmp_path / "loop.ssp")
    toml = tmp_path / "fr.toml"
    paper_toml = Path(scenario.BUILT_IN / "paper.toml").read_text()
    toml.write_text(paper_toml.replace('mode = "lock-step"', 'mode = "free-running"'))
    assert main(["export-ssp", str(toml), "--out", str(tmp_path / "no.ssp")]) == 2
    assert "free-running link" in capsys.readouterr().err


def test_jacobi_default_start_is_one_of_its_conventions(fmus, paper):
    """The default once named no convention at all, so a call without `initial` raised."""
    import inspect
    assert inspect.signature(run_jacobi).parameters["initial"].default == "propagated"
    assert np.array_equal(run_jacobi(fmus, paper, "winf", H, 0.05),
                          run_jacobi(fmus, paper, "winf", H, 0.05, initial="propagated"))
