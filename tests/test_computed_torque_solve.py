"""The computed-torque map solved by QR of B against the paper's normal equations
(cosim/laws/solves.py, docs/pil.md#the-computed-torque-solve): the same least-squares solution in
float64; in float32 the normal equations' error scales with kappa(B)^2, QR's with kappa(B)."""
import numpy as np
import pytest

from cosim.pil.host_float32 import Float32Function

U32 = 2.0 ** -24
N_POSES = 200


@pytest.fixture(scope="module")
def paper():
    from cosim import scenario
    from cosim.parameters import parameter_vector
    s = scenario.load("paper")
    return s, np.asarray(parameter_vector(s.parameter_set, **{**s.plant_overrides, **s.controller_model}))


def input_matrices(p, n, seed=0):
    """B(q) at n poses about the paper's start, as the mission visits them (roll, pitch, yaw and
    the arm within a few degrees of it)."""
    import casadi as ca
    from cosim import model
    from cosim import scenario
    q = ca.SX.sym("q", 9)
    f = ca.Function("B", [q], [model.input_matrix(q, ca.DM(p))])
    rng = np.random.default_rng(seed)
    q0 = np.array(scenario.load("paper").q0)
    return [np.array(f(q0 + rng.normal(size=9) * 0.05)) for _ in range(n)]


def solves():
    import casadi as ca
    from cosim import model
    B, w = ca.SX.sym("B", 9, 7), ca.SX.sym("w", 9)
    return {"normal-equations": ca.Function("ne", [B, w], [model.spd_solve(ca.mtimes(B.T, B), ca.mtimes(B.T, w))]),
            "qr": ca.Function("qr", [B, w], [model.least_squares_qr(B, w)])}


def test_qr_gives_the_least_squares_solution_as_the_normal_equations_do(paper):
    _, p = paper
    rng = np.random.default_rng(1)
    f = solves()
    for B in input_matrices(p, 20):
        w = rng.normal(size=9) * 10     # not in B's range: a residual is left, as for the law's w
        ref = np.linalg.lstsq(B, w, rcond=None)[0]
        for solve in f.values():
            assert np.allclose(np.array(solve(B, w)).ravel(), ref, rtol=0, atol=1e-12 * np.abs(ref).max())


def test_the_structural_zeros_of_b_are_not_reflected(paper):
    """B's joint block is the identity, zero above it: QR of the symbolic B needs no reflection
    of those columns below their diagonal, and the law's solve is cheaper for it."""
    import casadi as ca
    from cosim import model
    q, p, w = ca.SX.sym("q", 9), ca.SX.sym("p", paper[1].size), ca.SX.sym("w", 9)
    B = model.input_matrix(q, p)
    generic = ca.SX.sym("B", 9, 7)
    structured = ca.Function("s", [q, p, w], [model.least_squares_qr(B, w)], {"cse": True})
    dense = ca.Function("d", [generic, w], [model.least_squares_qr(generic, w)], {"cse": True})
    # the joints' torques are w's last three entries, exactly (B = [[N, 0], [0, I3]])
    q0, w0 = np.array(paper[0].q0), np.arange(1.0, 10.0)
    assert np.array_equal(np.array(structured(q0, paper[1], w0)).ravel()[4:], w0[6:])
    assert structured.n_instructions() < dense.n_instructions()


def test_in_float32_the_qr_error_is_kappa_b_and_the_normal_equations_kappa_b_squared(paper, tmp_path):
    """On the same float32 inputs (B and w rounded once), against the float64 least-squares
    solution of those inputs: QR within n kappa(B) u of |Gamma|, the normal equations not, and
    QR at least 20 times closer (measured: 88 times at the worst pose, 64 at the median)."""
    _, p = paper
    f32 = {}
    for name, f in solves().items():
        (tmp_path / name).mkdir()
        f32[name] = Float32Function(f, tmp_path / name)
    rng = np.random.default_rng(2)
    worst = {name: 0.0 for name in f32}
    kappa = 0.0
    for B in input_matrices(p, N_POSES):
        gamma = rng.normal(size=7) + np.r_[[5.0] * 4, [0.0] * 3]       # about hover's thrust
        w = B @ gamma + rng.normal(size=9) * 0.01
        B32, w32 = (x.astype(np.float32).astype(float) for x in (B, w))
        ref = np.linalg.lstsq(B32, w32, rcond=None)[0]
        kappa = max(kappa, np.linalg.cond(B32))
        for name, f in f32.items():
            got = f(B32.T.ravel(), w32)[0]            # column-major, as CasADi takes B
            worst[name] = max(worst[name], np.abs(got - ref).max() / np.abs(ref).max())
    assert worst["qr"] <= 7 * kappa * U32
    assert worst["normal-equations"] > 7 * kappa * U32
    assert worst["normal-equations"] > 20 * worst["qr"]


@pytest.mark.parametrize("law", ["hinf", "winf"])
def test_the_float32_law_with_qr_is_closer_to_its_float64_law(paper, law, tmp_path):
    """The whole sampled law in float32 (its own arithmetic before the solve included), against
    the float64 law on the same inputs: QR's largest error at least 10 times smaller (measured:
    26 times for both laws, over 200 states about the paper's start)."""
    import importlib
    s, p = paper
    module = importlib.import_module(f"cosim.laws.{law}")
    tuning = module.tuning_vector()
    rng = np.random.default_rng(3)
    states = []
    for _ in range(100):
        q = np.array(s.q0) + rng.normal(size=9) * 0.05
        states.append([q, rng.normal(size=9) * 0.1, q[2:] + rng.normal(size=7) * 0.02, rng.normal(size=7) * 0.1,
                       rng.normal(size=7) * 0.1, rng.normal(size=7) * 0.01, rng.normal(size=7) * 0.01, 0, s.Ts])
    worst = {}
    for solve in ("normal-equations", "qr"):
        f = module.sample(solve)
        (tmp_path / solve).mkdir()
        f32 = Float32Function(f, tmp_path / solve)
        errors = []
        for x in states:
            x32 = [np.asarray(v, dtype=np.float32).astype(float) for v in [*x, p, tuning]]
            g64 = np.array(f(*x32)[0]).ravel()
            errors.append(np.abs(f32(*x32)[0] - g64).max() / np.abs(g64).max())
        worst[solve] = max(errors)
    assert worst["normal-equations"] > 10 * worst["qr"]


def test_a_scenario_chooses_the_solve_and_a_campaign_can_vary_it():
    from cosim import scenario
    from cosim.campaign.definition import parse
    s = scenario.load("paper")
    assert s.solve == "normal-equations" and scenario.to_table(s)["controller"]["solve"] == "normal-equations"
    campaign = parse({"name": "solves", "scenario": "paper", "design": "grid", "factor": [
        {"target": "controller.solve", "values": ["normal-equations", "qr"]}]})
    assert [f.target for f in campaign.factors] == ["controller.solve"]
    table = scenario.to_table(s)
    table["controller"]["solve"] = "qr"
    qr = scenario.parse(table)
    assert qr.solve == "qr" and scenario.parse(scenario.to_table(qr)).solve == "qr"
    table["controller"]["solve"] = "svd"
    with pytest.raises(scenario.ScenarioError, match="solve"):
        scenario.parse(table)


def test_a_variant_is_another_model_and_only_a_law_with_the_map_has_one():
    from cosim.fmubuild.builder import BuildError, _choose_solve, build_fmu
    from cosim.fmubuild.definitions import load_definition
    from cosim.fmubuild.model_description import model_description
    default, variant = load_definition("winf"), load_definition("winf")
    _choose_solve(variant, "qr")
    _, guid = model_description(default, [], "test")
    _, variant_guid = model_description(variant, [], "test")
    assert guid != variant_guid and "qr" in variant.DESCRIPTION
    assert [f.name() for f in variant.functions()] == [f.name() for f in default.functions()]
    with pytest.raises(BuildError, match="no computed-torque solve"):
        build_fmu("lqr", solve="qr")
    with pytest.raises(BuildError, match="no computed-torque solve"):
        build_fmu("plant", solve="qr")


def test_build_refuses_a_solve_it_does_not_know_or_an_fmu_without_the_map():
    from cosim.api.build import build
    from cosim.api.errors import UsageError
    with pytest.raises(UsageError, match="plant has no computed-torque map"):
        build(["plant"], solve="qr", log=None)
    with pytest.raises(UsageError, match="expected one of"):
        build(["winf"], solve="svd", log=None)


def test_on_the_board_the_qr_firmware_flies_closer_to_its_float64_law(fmus):
    """W-infinity's first second on the emulated STM32F405, each solve's firmware beside its own
    FMU: the variant's FMU flies (another GUID) and its largest command difference per sample
    is at least 5 times smaller."""
    from pil_harness import short_scenario, tools_or_skip
    from cosim.run import run_scenario
    tools_or_skip()
    flown = {}
    for solve in ("normal-equations", "qr"):
        s = short_scenario(1.0)
        s.solve = solve
        result, _ = run_scenario(s, "winf", fmus, target="qemu")
        assert not result.diverged and not result.failure
        flown[solve] = result
    assert flown["qr"].guids["winf"] != flown["normal-equations"].guids["winf"]
    ne, qr = (flown[k].target["command_difference_relative_max"] for k in ("normal-equations", "qr"))
    assert qr < ne / 5


def test_a_scenario_with_qr_flies_the_variant_fmus_on_the_host(fmus):
    """The variant (another GUID) flies; in float64 both solves give the same loop, to the link's
    float32 rounding."""
    from cosim import scenario
    from cosim.run import run_scenario
    flown = {}
    for solve in ("normal-equations", "qr"):
        s = scenario.load("paper")
        s.stop_time, s.solve = 0.4, solve
        flown[solve], _ = run_scenario(s, "hinf", fmus)
    assert flown["qr"].guids["hinf"] != flown["normal-equations"].guids["hinf"]
    a, b = (np.asarray(flown[k].data, dtype=float) for k in ("normal-equations", "qr"))
    assert a.shape == b.shape and np.allclose(a, b, rtol=1e-5, atol=1e-7)


def test_run_json_names_a_variant_solve_only():
    from cosim import scenario
    from cosim.results.folders import run_metadata
    from types import SimpleNamespace
    result = SimpleNamespace(failure=None, diverged=False, divergence="", stop_time=1.0, link={}, guids={},
                             wall_time=0.0, target=None, master="fmpy", master_reason=None)
    s = scenario.load("paper")
    assert "solve" not in run_metadata(s, "winf", result, {})
    s.solve = "qr"
    assert run_metadata(s, "winf", result, {})["solve"] == "qr"
