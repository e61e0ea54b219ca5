"""Every command that flies gives the same flight of the same scenario: `fly`, `compare`,
`regress`, a campaign's one sample and the calibration's evaluator each fly it through the one
loop assembly (cosim/run.py fly_instances) with the FMUs the scenario names (cosim/run.py
fmu_name: the variant of its computed-torque solve), so their indexes are equal bit for bit,
the three that write a series write the same bytes, and each names the same FMUs by GUID.

The matrix holds one scenario per field a flight could forget: the solve (QR), sensor noise,
a free-running link, link faults, a Ts change, each law and a user's controller FMU. The paper
mission is flown for 0.5 s (125 samples): long enough for every index to be non-zero, short
enough for the whole matrix to take well under a minute of flying. In float64 the two solves
agree to about 1e-13, and over this half second to the last bit: a command that flew the
normal-equation FMUs for a QR scenario gives the very same indexes, so the GUIDs are what catch it."""
import json
from pathlib import Path

import pytest

from cosim import api, scenario as scenarios
from cosim.api.calibrate import calibrate
from cosim.artifacts import with_variants
from cosim.calibration import fit_file
from cosim.calibration.evaluator import Evaluator
from cosim.campaign import definition
from cosim.campaign.sampling import SampleMaker
from cosim.run import flown_fmus, fmu_name

STOP = 0.5
# name: (edits of paper.toml: (old, new) pairs, text appended)
VARIANTS = {
    "default": ((), ""),
    "solve qr": ((("Ts = 0.004", 'Ts = 0.004\nsolve = "qr"'),), ""),
    "sensor noise": ((), "\n[sensor]\nq_noise = 0.001\nqd_noise = 0.01\n"),
    # free-running carries a frame per period: at Ts = 4 ms its 77-byte frames need 192,500 baud
    "free-running link": ((('mode = "lock-step"', 'mode = "free-running"'), ("baud = 115200", "baud = 460800")), ""),
    "link faults": ((("bit_error_rate = 0.0", "bit_error_rate = 2e-5"), ("drop_rate = 0.0", "drop_rate = 0.02")), ""),
    "Ts 2 ms": ((("Ts = 0.004", "Ts = 0.002"),), ""),
}
PAIR = ["hinf", "winf"]     # the calibration's ratio: every variant flies it


def scenario_file(tmp, variant):
    edits, appended = VARIANTS[variant]
    text = scenarios.resolve("paper").read_text()
    for old, new in edits:
        assert text.count(old) == 1, old
        text = text.replace(old, new)
    path = tmp / f"{variant.replace(' ', '-')}.toml"
    path.write_text(text + appended)
    return path


def campaign_file(tmp, scenario_path, controllers):
    path = tmp / "one-sample.toml"
    names = ", ".join(f'"{c}"' for c in controllers)
    path.write_text(f'name = "one-sample"\nscenario = "{scenario_path.as_posix()}"\nstop_time = {STOP}\n'
                    f"runs = 1\ncontrollers = [{names}]\n")
    return path


def the_scenario(campaign_path):
    """The campaign's sample 0, the scenario every command flies here (its link and sensor
    seeds are the sample's)."""
    return SampleMaker(definition.load(str(campaign_path))).at(0).scenario


def run_json(folder):
    return json.loads((folder / "run.json").read_text())


def guids_of(files):
    from fmpy import read_model_description
    return {name: read_model_description(str(path)).guid for name, path in files.items()}


def matrix():
    return [pytest.param(v, PAIR + (["lqr", "pd"] if v == "default" else []), id=v) for v in VARIANTS]


@pytest.mark.parametrize("variant, controllers", matrix())
def test_every_command_flies_the_same_flight(tmp_path, fmus, pd_fmu, variant, controllers):
    names = [str(pd_fmu) if c == "pd" else c for c in controllers]
    campaign_path = campaign_file(tmp_path, scenario_file(tmp_path, variant), names)
    s = the_scenario(campaign_path)
    files = with_variants(fmus, [s.solve])
    quiet = {"log": lambda line: None}

    flown = {c: api.fly(s, c, tmp_path / "fly", figures=False, report=False, **quiet) for c in names}
    compared = api.compare(s, names, out=tmp_path / "compare", figures=False, report=False, **quiet)
    regressed = {c: api.regress(s, tmp_path / f"ref-{i}.csv", controller=c, update=True, out=tmp_path / "regress",
                                figures=False, report=False, **quiet) for i, c in enumerate(names)}
    made = api.campaign(campaign_path, tmp_path / "campaign", engine="local", workers=1, figures=False,
                        report=False, **quiet)
    rows = {r["controller"]: r for r in _rows(made.folder)}

    for c in names:
        one = flown[c]
        assert one.status == "completed", (c, one.error)
        record = run_json(one.folder)
        by_name = compared.runs[Path(c).name if c.endswith(".fmu") else c]
        # the same FMUs, by GUID: the files the scenario names (the solve's variant for a law that has one)
        expected = guids_of(flown_fmus(s, _controller(c), files))
        assert list(record["fmu_guids"].values()) == [expected["plant"], expected["controller"]]
        for other in (by_name.folder, regressed[c].folder):
            assert run_json(other)["fmu_guids"] == record["fmu_guids"]
            assert run_json(other)["indexes"] == record["indexes"]
            assert (other / "timeseries.csv").read_bytes() == (one.folder / "timeseries.csv").read_bytes()
        row = rows[str(_controller(c))]
        assert [row[f"ISE_{k}"] for k in record["indexes"]["ISE"]] == list(record["indexes"]["ISE"].values())
        assert row["IADU"] == record["indexes"]["IADU"]
    manifest = json.loads((made.folder / "campaign.json").read_text())
    for c in names:
        key = next(k for k in manifest["fmu_guids"] if k != "plant" and k.split("@")[0] == str(_controller(c)))
        assert manifest["fmu_guids"][key] == list(run_json(flown[c].folder)["fmu_guids"].values())[1]
    assert manifest["fmu_guids"]["plant"] == list(run_json(flown[names[0]].folder)["fmu_guids"].values())[0]

    evaluation = _evaluate(tmp_path, campaign_path, s, fmus)
    hinf, winf = (run_json(flown[c].folder)["indexes"] for c in PAIR)
    assert evaluation.failure == ""
    assert evaluation.fmu_guids == {**run_json(flown["hinf"].folder)["fmu_guids"], **run_json(flown["winf"].folder)["fmu_guids"]}
    assert evaluation.per_seed["IADU"] == [hinf["IADU"] / winf["IADU"]]
    for k, v in hinf["ISE"].items():
        assert evaluation.per_seed[f"ISE_{k}"] == [v / winf["ISE"][k]]


def _controller(c):
    from cosim.laws.external import external
    return external(c) or c


def _rows(folder):
    import pyarrow.parquet as pq
    return pq.read_table(folder / "runs.parquet").to_pylist()


def _evaluate(tmp, campaign_path, s, fmus):
    """The calibration's evaluator at a factor of scale 1 (x * 1.0 is x, bit for bit), its one
    seed the campaign sample's link seed, so it flies the very scenario above."""
    table = {"name": "one-sample", "scenario": str(definition.load(str(campaign_path)).scenario),
             "stop_time": STOP,
             "factor": [{"target": "plant.m_q", "scale": True, "distribution": "uniform", "low": 0.5, "high": 2.0}],
             "fit": {"seeds": [s.link.seed]}}
    plan = fit_file.parse(table, str(tmp / "fit.toml"), base_dir=tmp)
    with Evaluator(plan, with_variants(fmus, plan.campaign.solves), engine="local", workers=1) as evaluator:
        (evaluation,) = evaluator.evaluate([[1.0]])
    return evaluation


def test_a_campaign_and_a_calibration_of_a_qr_scenario_fly_and_record_the_qr_fmus(tmp_path, fmus):
    """The hole this closes: the base scenario says solve = "qr"; campaign.json must name the QR
    FMUs (by digest and GUID) and fit.json the GUIDs its runs flew, not the normal-equation FMUs
    both used to fly."""
    from cosim.artifacts import solve_variant_fmus
    from cosim.campaign.runner import fmu_digests
    scenario_path = scenario_file(tmp_path, "solve qr")
    qr = solve_variant_fmus("qr")
    flown = {"plant": fmus["plant"], **{f"{n}@qr": qr[n] for n in PAIR}}
    made = api.campaign(campaign_file(tmp_path, scenario_path, PAIR), tmp_path / "out", engine="local", workers=1,
                        figures=False, report=False, log=lambda line: None)
    manifest = json.loads((made.folder / "campaign.json").read_text())
    assert manifest["fmus"] == fmu_digests(flown)
    assert manifest["fmu_guids"] == guids_of(flown)
    assert set(manifest["fmus"].values()).isdisjoint(fmu_digests({n: fmus[n] for n in PAIR}).values())

    calibration = tmp_path / "fit.toml"
    calibration.write_text(f'name = "qr"\nscenario = "{scenario_path.as_posix()}"\nstop_time = {STOP}\n'
                           '[[factor]]\ntarget = "plant.m_q"\nscale = true\ndistribution = "uniform"\n'
                           'low = 0.9\nhigh = 1.1\n[fit]\ngenerations = 1\npopulation = 1\nprofile_points = 2\n')
    fitted = calibrate(calibration, tmp_path / "out", engine="local", workers=1, figures=False,
                           log=lambda line: None)
    guids = guids_of({"plant": fmus["plant"], **{n: qr[n] for n in PAIR}})
    assert json.loads((fitted.folder / "fit.json").read_text())["fmu_guids"] == guids


def test_the_exported_loop_carries_the_fmu_of_the_scenarios_solve(tmp_path, fmus):
    """export-ssp of a QR scenario packs the QR variant as the law's FMU (the SSP names it as
    the law, its parameters bound as for the default's)."""
    import zipfile
    from cosim.api.export import export_ssp
    from cosim.artifacts import solve_variant_fmus
    path = export_ssp(scenario_file(tmp_path, "solve qr"), "hinf", tmp_path / "qr.ssp")
    with zipfile.ZipFile(path) as z:
        z.extract("resources/hinf.fmu", tmp_path)
    packed = guids_of({"hinf": tmp_path / "resources" / "hinf.fmu"})["hinf"]
    assert packed == guids_of(solve_variant_fmus("qr"))["hinf"] != guids_of(fmus)["hinf"]


def test_the_loop_is_put_together_in_one_place():
    """run_loop is called by the one assembly alone (cosim/run.py fly_instances): a command that
    made its own call would fly whatever it remembered of the scenario."""
    import re
    root = Path(__file__).resolve().parents[1] / "cosim"
    calls = [f"{p.relative_to(root)}:{n}" for p in sorted(root.rglob("*.py"))
             for n, line in enumerate(p.read_text().splitlines(), 1)
             if re.search(r"\brun_loop\(", line) and not line.lstrip().startswith("def ")]
    assert len(calls) == 1 and calls[0].startswith("run.py:"), calls
    text = (root / "run.py").read_text()
    body = text[text.index("def fly_instances("):]
    assert int(calls[0].split(":")[1]) > text[:text.index("def fly_instances(")].count("\n")
    assert "run_loop(" in body[:body.index("\ndef ")]


def test_a_campaign_varying_the_solve_flies_each_samples_own_fmus(tmp_path, fmus):
    """A factor on controller.solve: each sample flies the FMUs of its own solve (its GUIDs as
    fly's of the same sample), and campaign.json lists both builds."""
    campaign_path = tmp_path / "solves.toml"
    campaign_path.write_text(f'name = "solves"\nscenario = "paper"\nstop_time = {STOP}\ndesign = "grid"\n'
                             'controllers = ["hinf"]\n[[factor]]\ntarget = "controller.solve"\n'
                             'values = ["normal-equations", "qr"]\n')
    made = api.campaign(campaign_path, tmp_path / "out", engine="local", workers=1, figures=False, report=False,
                        log=lambda line: None)
    manifest = json.loads((made.folder / "campaign.json").read_text())
    assert sorted(manifest["fmu_guids"]) == ["hinf", "hinf@qr", "plant"]
    assert manifest["fmu_guids"]["hinf"] != manifest["fmu_guids"]["hinf@qr"]
    maker = SampleMaker(definition.load(str(campaign_path)))
    for row in _rows(made.folder):
        s = maker.at(row["sample"]).scenario
        assert s.solve == row["controller.solve"]
        one = api.fly(s, "hinf", tmp_path / "fly", figures=False, report=False, log=lambda line: None)
        assert run_json(one.folder)["fmu_guids"]["hinf"] == manifest["fmu_guids"][fmu_name("hinf", s.solve)]
        assert row["IADU"] == one.indexes["IADU"]
