"""`uam-cosim calibrate` (cosim/calibration/): the calibration file's checks, the fit's wiring and
its identifiability report on an evaluator whose answer is known, and a small real fit flown
end to end."""
import csv
import json
import math

import numpy as np
import pytest

from cosim.calibration import fit_file, report
from cosim.calibration.evaluator import Evaluation, Evaluator
from cosim.calibration.fit import run_fit
from cosim.campaign.definition import CampaignError

HEAD = 'name = "f"\nscenario = "paper"\nstop_time = 2.0\n'
L0_B1 = ('[[factor]]\nname = "L0 b1 x"\ntarget = "controller.winf.L0[4]"\nscale = true\ndistribution = "loguniform"\n'
         'low = 1.0\nhigh = 1000.0\n')
GUST = '[[factor]]\ntarget = "disturbance[0].y"\ndistribution = "uniform"\nlow = -1.0\nhigh = 1.0\n'


def plan_of(tmp_path, text):
    path = tmp_path / "fit.toml"
    path.write_text(HEAD + text)
    return fit_file.load(path)


@pytest.mark.parametrize("text, message", [
    ('design = "grid"\n' + L0_B1, "design, runs: a calibration chooses its own samples"),
    ('controllers = ["lqr", "winf"]\n' + L0_B1, "controllers, baseline: a calibration fits the paper's ratio"),
    ('', "factor: give at least one quantity to fit"),
    (L0_B1.replace('distribution = "loguniform"\nlow = 1.0\nhigh = 1000.0', 'values = [1.0, 2.0]'),
     "factor\\[0\\]: a fitted quantity is uniform or loguniform"),
    (L0_B1 + '[fit]\nrows = ["b4"]\n', "fit.rows: expected a list of Table 2 rows"),
    (L0_B1 + '[fit]\nseeds = [-1]\n', "fit.seeds: expected a list of seeds"),
    (L0_B1 + '[fit]\nbudget = 3\n', "fit.budget: unknown field"),
])
def test_a_bad_calibration_file_names_its_field(tmp_path, text, message):
    with pytest.raises(CampaignError, match=message):
        plan_of(tmp_path, text)


class KnownAnswer:
    """An evaluator whose ratios are functions of the parameters: b1 = paper x (p0 / 30), psi
    = paper x p0 / 30 too, and the second parameter moves nothing."""
    flown = 0

    def __init__(self, plan):
        self.plan = plan

    def evaluate(self, points):
        out = []
        for values in points:
            e = Evaluation([float(v) for v in values])
            for row, paper in fit_file.PAPER.items():
                factor = values[0] / 30.0 if row in ("ISE_b1", "ISE_psi") else 10.0
                e.ratios[row], e.per_seed[row] = paper * factor, [paper * factor]
            e.objective = float(np.mean(np.square(e.residuals(self.plan.rows))))
            out.append(e)
            self.flown += 2
        return out


def test_the_fit_finds_a_known_answer_and_reports_what_it_cannot_tell(tmp_path):
    plan = plan_of(tmp_path, L0_B1 + GUST + '[fit]\nrows = ["b1", "psi"]\ngenerations = 12\npopulation = 8\n')
    fit = run_fit(plan, KnownAnswer(plan))
    assert fit.best.values[0] == pytest.approx(30.0, rel=0.1)            # where b1 and psi are the paper's
    assert fit.best.objective < 1e-2 <= fit.at_base.objective
    assert fit.rank == 1                                                # the gust's y moves no fitted row
    lines = report.markdown(plan, fit, "f")
    assert "rank 1 of 2" in lines and "disturbance[0].y: " in lines and "(flat: not identifiable" in lines
    assert set(fit.unreproduced) == {"ISE_x", "ISE_y", "ISE_z", "ISE_b2", "ISE_b3", "IADU"}   # all stuck at 10x
    assert len(fit.generations) == 12 and fit.generations == sorted(fit.generations, reverse=True)
    profile = fit.profiles["L0 b1 x"]
    assert len(profile) == plan.profile_points and min(profile, key=lambda e: e.objective).values[0] < 100


def test_a_small_fit_flies_end_to_end_and_its_figures_agree_with_its_runs(tmp_path, fmus):
    from cosim.api.calibrate import calibrate
    path = tmp_path / "small.toml"
    path.write_text(HEAD + L0_B1 + '[fit]\nrows = ["b1"]\ngenerations = 1\npopulation = 2\nprofile_points = 3\n')
    result = calibrate(path, tmp_path / "out", engine="local", workers=2, progress=False)
    saved = json.loads((result.folder / "fit.json").read_text())
    with open(result.folder / "evaluations.csv") as f:
        rows = list(csv.DictReader(f))
    search = [r for r in rows if r["stage"] == "search"]
    assert len(search) == saved["evaluations"] == len(result.fit.history) and len(rows) == 1 + len(search) + 3
    best = result.fit.best
    assert best.objective == min(float(r["objective"]) for r in rows if r["stage"] in ("base", "search"))
    assert best.objective == pytest.approx(math.log(best.ratios["ISE_b1"] / fit_file.PAPER["ISE_b1"]) ** 2)
    # a stiffer W-infinity arm loop lowers its b1 error: H/W on b1 grows along the profile
    profile = sorted(result.fit.profiles["L0 b1 x"], key=lambda e: e.values[0])
    assert [e.ratios["ISE_b1"] for e in profile] == sorted(e.ratios["ISE_b1"] for e in profile)
    assert (result.folder / "figures" / "profiles.png").stat().st_size > 10_000
    # the runs are the loop's own: flown again, the best candidate gives the same ratios exactly
    with Evaluator(result_plan(path), fmus, engine="local", workers=1) as again:
        assert again.evaluate([best.values])[0].ratios == best.ratios


def result_plan(path):
    return fit_file.load(path)


def test_a_candidate_that_raises_or_has_no_finite_ratio_fails_alone(tmp_path, fmus):
    """A free-running link too slow for Ts raises when the run begins: the candidate fails with
    that reason and the others are scored; an index of 0 in the baseline leaves no ratio."""
    from cosim.calibration.evaluator import _score
    from cosim.calibration.fit import from_u
    plan = plan_of(tmp_path, '[base]\n"link.mode" = "free-running"\n[[factor]]\ntarget = "link.baud"\n'
                             'distribution = "loguniform"\nlow = 9600.0\nhigh = 921600.0\n[fit]\nrows = ["b1"]\n')
    with Evaluator(plan, fmus, engine="local", workers=1) as evaluator:
        slow, fast = evaluator.evaluate([[9600.0], [921600.0]])
    assert slow.failure.startswith("failed: hinf (seed 0): LinkTooSlow") and slow.objective == 100.0
    assert not fast.failure and math.isfinite(fast.objective)
    results = {(0, c): {"diverged": False, "indexes": {"ISE": {k: 1.0 for k in ("psi", "x", "y", "z", "b1", "b2",
                                                                              "b3")}, "IADU": 1.0}} for c in plan.pair}
    results[(0, plan.pair[1])]["indexes"]["ISE"]["b1"] = 0.0
    e = Evaluation([1.0])
    _score(e, results, plan)
    assert e.failure == "a fitted row's ratio is not finite: ISE_b1" and e.objective == 100.0
    f = plan.factors[0]
    assert from_u(f, math.log10(f.high)) == f.high and from_u(f, math.log10(f.low)) == f.low


@pytest.mark.parametrize("sensor", ['[base]\n"sensor.q_noise" = 0.002\n', '[base.sensor]\nq_noise = 0.002\n'])
def test_a_calibration_with_sensor_noise_flies_each_seed_with_its_own_noise(tmp_path, fmus, sensor):
    """Each seed of the fit draws the sensors' noise anew (as the link's faults), the same seed
    the same noise: what the evaluator flies, read from the measurement the controller received."""
    from cosim.calibration.evaluator import scenario_at
    from cosim.columns import MEASURED, STATE
    from cosim.run import run_scenario
    plan = plan_of(tmp_path, L0_B1 + sensor + '[fit]\nseeds = [0, 1]\n')
    noise = {}
    for seed in (0, 1, 1):
        s = scenario_at(plan.campaign, [10.0], seed)
        s.stop_time = 0.1
        assert s.sensor.noise[:9] == [0.002] * 9 and s.sensor.seed == s.link.seed == seed
        result, _ = run_scenario(s, "winf", fmus)
        e = result.data[:, MEASURED][:, :9] - result.data[:, STATE][:, :9]
        assert 0.5 < np.std(e) / 0.002 < 1.5
        if seed in noise:
            assert np.array_equal(noise[seed], e)          # the same seed, the same noise
        noise[seed] = e
    assert not np.allclose(noise[0], noise[1])
