"""The hand-written C passes each generated function's arguments by the names the build reads
from the CasADi Function (model_variables.h), never by a position written by hand."""
from pathlib import Path
import re

import casadi as ca
import numpy as np
import pytest

from cosim.laws import structure as laws
from cosim.loop.fmu_instance import FmuInstance
from cosim.fmubuild import builder
from cosim.fmubuild.definitions import BuildError, load_definition
from controller_inputs import hover_inputs

ROOT = Path(__file__).resolve().parents[1]


def _hinf_with_sample(monkeypatch, make_sample):
    """build_fmu('hinf') sees a definition whose sample function is make_sample(the real one)."""
    definition = load_definition("hinf")
    real = definition.functions()[0]
    definition.functions = lambda: [make_sample(real)]
    monkeypatch.setattr(builder, "load_definition", lambda name: definition)


def _resigned(f, names):
    """f with its inputs in the order `names` (any subset: a left-out input is 0)."""
    syms = {n: ca.SX.sym(n, f.size_in(i)) for i, n in enumerate(f.name_in())}
    out = f.call({n: syms[n] for n in names})
    return ca.Function(f.name(), [syms[n] for n in names], [out[n] for n in f.name_out()],
                       list(names), list(f.name_out()))


def _gammas(path, steps=5):
    with FmuInstance(path, "hinf") as ctrl:
        ctrl.initialize(**hover_inputs(dz=-0.2))
        out = []
        for k in range(steps):
            ctrl.do_step(k * 0.004, 0.004)
            out.append(ctrl.get("Gamma").copy())
    return np.array(out)


def test_reordered_sample_arguments_give_the_same_controller(monkeypatch, tmp_path, fmus):
    """The argument order lives in the Function alone: reversing it changes nothing the FMU
    computes (same expressions, so the same bits)."""
    _hinf_with_sample(monkeypatch, lambda f: _resigned(f, list(reversed(f.name_in()))))
    reordered = builder.build_fmu("hinf", tmp_path, force=True).path
    expected = _gammas(fmus["hinf"])
    assert np.abs(expected).max() > 1.0          # a real command, not zeros
    assert np.array_equal(_gammas(reordered), expected)


def test_a_sample_function_lacking_an_input_the_core_sets_is_a_build_error(monkeypatch, tmp_path):
    _hinf_with_sample(monkeypatch, lambda f: _resigned(f, [n for n in f.name_in() if n != "first"]))
    with pytest.raises(BuildError, match=r"hinf_sample.*missing first"):
        builder.build_fmu("hinf", tmp_path, force=True)
    assert not (tmp_path / "hinf.fmu").exists()


def test_the_core_passes_exactly_the_laws_signature():
    core = (ROOT / "fmu/common/sampled_controller.c").read_text()
    assert tuple(re.findall(r"s->arg\[SAMPLE_IN_(\w+)\]", core)) == laws.SAMPLE_INPUTS
    # compute_sample and directional_derivative each set the three results
    assert tuple(re.findall(r"s->res\[SAMPLE_OUT_(\w+)\]", core)) == laws.SAMPLE_OUTPUTS * 2


def test_the_core_passes_the_forward_derivative_every_argument_it_adds():
    """The forward derivative's own arguments (nominal outputs and seeds) are each set once; its
    first inputs are the sample's, set by set_sample_inputs (a STATIC_CHECK holds the indexes)."""
    from cosim.laws import hinf
    forward = laws.sample_forward(hinf.sample())
    core = (ROOT / "fmu/common/sampled_controller.c").read_text()
    added = [n for n in forward.name_in() if n not in laws.SAMPLE_INPUTS]
    assert forward.name_in()[:len(laws.SAMPLE_INPUTS)] == list(laws.SAMPLE_INPUTS)
    assert re.findall(r"s->arg\[SAMPLE_FWD_IN_(\w+)\]", core) == added
    assert re.findall(r"s->res\[SAMPLE_FWD_OUT_(\w+)\]", core) == forward.name_out()


def test_no_hand_written_argument_position():
    for c in sorted((ROOT / "fmu").rglob("*.c")):
        assert not re.findall(r"\b(?:arg|res)\[\d+\]", c.read_text()), c
