"""A user's controller FMU has its own identity wherever a controller is recorded: its name is
the file's name with the suffix ('hinf.fmu'), never a registered law's, in the results folder,
run.json, Table 2 and a regression reference, and a reference flies that FMU again from any
working folder. The user's FMU is the pythonfmu PD law (tests/fixtures/pd_controller.py),
copied under the name of a law."""
import hashlib
import json
from pathlib import Path
import re
import shutil

import pytest

from cosim.cli import main
from model_description_edits import remove, rewrite

STOP = ["--stop-time", "0.2", "--quiet", "--no-figures", "--no-report"]
ROOT = Path(__file__).resolve().parents[1]


def run_cli(argv, capsys):
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


def sha256(path):
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def copy_as(fmu, path):
    path.parent.mkdir(parents=True, exist_ok=True)
    return Path(shutil.copy(fmu, path))


def rebuilt(fmu, path):
    """The same law in another file: only the description differs, so its sha256 does."""
    path.parent.mkdir(parents=True, exist_ok=True)
    return rewrite(fmu, path, lambda root: root.set("description", "the same PD law, rebuilt"))


def header(reference):
    return dict(line[2:].split(": ", 1) for line in reference.read_text().splitlines()
                if line.startswith("# ") and ": " in line)


def test_no_law_is_named_as_an_fmu_and_an_fmu_named_hinf_is_not_hinf(pd_fmu, tmp_path):
    from cosim.laws.external import check, is_fmu_path
    from cosim.laws.registry import NAMES
    assert NAMES and not any(is_fmu_path(n) for n in NAMES)
    for law in NAMES:
        c = check(copy_as(pd_fmu, tmp_path / f"{law}.fmu"))
        assert c == f"{law}.fmu" and c != law and c not in NAMES


def test_run_of_an_fmu_named_hinf_is_recorded_as_that_fmu_and_its_folder_regresses(pd_fmu, tmp_path, capsys,
                                                                                  monkeypatch, fmus):
    fmu = copy_as(pd_fmu, tmp_path / "mine" / "hinf.fmu")
    monkeypatch.chdir(tmp_path / "mine")
    code, out, err = run_cli(["run", "paper", "--controller", "hinf.fmu", "--out", str(tmp_path / "out"), *STOP],
                             capsys)
    assert code == 0, err
    folder = Path(out.strip().splitlines()[-1])
    assert folder.name.startswith("paper-hinf.fmu-")
    assert "hinf.fmu: completed" in err and not re.search(r"^hinf: ", err, re.MULTILINE)
    run = json.loads((folder / "run.json").read_text())
    assert (run["controller"], run["controller_fmu"], run["controller_sha256"]) == ("hinf.fmu", str(fmu), sha256(fmu))
    # a reference made from that folder records the FMU (not the law), from any working folder
    monkeypatch.chdir(tmp_path)
    ref = tmp_path / "refs" / "from-folder.csv"
    ref.parent.mkdir()
    code, _, err = run_cli(["regress", str(folder), "--update", "--reference", str(ref), "--quiet"], capsys)
    assert code == 0, err
    h = header(ref)
    assert (h["controller"], json.loads(h["controller-fmu"]), h["controller-sha256"]) == \
        ("hinf.fmu", "../mine/hinf.fmu", sha256(fmu))
    code, out, err = run_cli(["regress", str(folder), "--reference", str(ref), "--out", "checks", "--quiet",
                              "--no-figures", "--no-report"], capsys)
    assert code == 0 and "PASSED" in out, out + err


def test_compare_an_fmu_named_winf_beside_hinf_is_no_w_infinity_in_table_2(pd_fmu, tmp_path, capsys, monkeypatch,
                                                                           fmus):
    copy_as(pd_fmu, tmp_path / "winf.fmu")
    monkeypatch.chdir(tmp_path)
    code, _, err = run_cli(["compare", "paper", "--controllers", "hinf,winf.fmu", "--baseline", "winf",
                            "--out", str(tmp_path / "out"), *STOP], capsys)
    assert code == 2 and "--baseline winf: not among the controllers flown" in err   # the law winf is not flown
    code, out, err = run_cli(["compare", "paper", "--controllers", "hinf,winf.fmu", "--out", str(tmp_path / "out"),
                              *STOP], capsys)
    assert code == 0, err
    folder = Path(out.strip().splitlines()[-1])
    table = json.loads((folder / "table2.json").read_text())
    assert table["controllers"] == ["hinf", "winf.fmu"] and table["baseline"] == "winf.fmu"
    assert all("paper_ratio" not in row for row in table["rows"])   # the paper's ratio is the two laws'
    head = (folder / "table2.md").read_text().splitlines()[0]
    assert head == "| index | H-infinity | winf.fmu | H-infinity / winf.fmu |"
    assert "controller_fmu" not in json.loads((folder / "hinf" / "run.json").read_text())
    assert json.loads((folder / "winf.fmu" / "run.json").read_text())["controller_fmu"] == str(tmp_path / "winf.fmu")


def test_a_reference_of_an_fmu_named_hinf_flies_that_fmu_again_not_the_law(pd_fmu, tmp_path, capsys, monkeypatch,
                                                                          fmus):
    fmu = copy_as(pd_fmu, tmp_path / "fmus" / "hinf.fmu")
    (tmp_path / "refs").mkdir()
    (tmp_path / "elsewhere").mkdir()
    monkeypatch.chdir(tmp_path / "refs")
    code, _, err = run_cli(["regress", "paper", "--controller", "../fmus/hinf.fmu", "--update", "--reference",
                            "hinf.csv", "--stop-time", "0.4", "--out", "out", "--quiet"], capsys)
    assert code == 0, err
    h = header(tmp_path / "refs" / "hinf.csv")
    assert (h["controller"], json.loads(h["controller-fmu"]), h["controller-sha256"]) == \
        ("hinf.fmu", "../fmus/hinf.fmu", sha256(fmu))
    monkeypatch.chdir(tmp_path / "elsewhere")
    code, out, err = run_cli(["regress", "paper", "--reference", "../refs/hinf.csv", "--out", "out", "--quiet",
                              "--no-figures", "--no-report"], capsys)
    assert code == 0 and "PASSED" in out, out + err
    run = json.loads((Path(out.strip().splitlines()[-1]) / "run.json").read_text())
    assert (run["controller"], run["controller_fmu"]) == ("hinf.fmu", str(fmu))
    code, _, err = run_cli(["regress", "paper", "--controller", "hinf", "--reference", "../refs/hinf.csv",
                            "--out", "other", "--quiet"], capsys)
    assert code == 2 and "made by hinf.fmu, --controller is hinf" in err and not Path("other").exists()


def test_a_reference_of_mypd_is_checked_without_controller_and_a_missing_fmu_is_bad_input(pd_fmu, tmp_path, capsys,
                                                                                         monkeypatch, fmus):
    work, other = tmp_path / "work", tmp_path / "other"
    fmu = copy_as(pd_fmu, work / "mypd.fmu")
    other.mkdir()
    monkeypatch.chdir(work)
    ref = work / "mypd.csv"
    code, _, err = run_cli(["regress", "paper", "--controller", "mypd.fmu", "--update", "--reference", "mypd.csv",
                            "--stop-time", "0.4", "--out", "out", "--quiet"], capsys)
    assert code == 0, err
    monkeypatch.chdir(other)
    # a reference written before the FMU's file was recorded names its stem alone
    legacy = work / "legacy.csv"
    legacy.write_text("".join(line for line in ref.read_text().splitlines(keepends=True)
                              if not line.startswith("# controller")).replace("# versions:", "# controller: mypd\n"
                                                                                "# versions:", 1))
    code, _, err = run_cli(["regress", "paper", "--reference", str(legacy), "--out", "legacy", "--quiet"], capsys)
    assert code == 2 and "made by mypd, which is no registered law" in err and "--controller PATH.fmu" in err, err
    code, out, err = run_cli(["regress", "paper", "--reference", str(legacy), "--controller", str(fmu), "--out", "out",
                              "--quiet", "--no-figures", "--no-report"], capsys)
    assert code == 0 and "PASSED" in out, out + err
    rebuilt(pd_fmu, fmu)       # the user rebuilt it: it flies, and the check says it changed
    code, out, err = run_cli(["regress", "paper", "--reference", str(ref), "--out", "out", "--quiet", "--no-figures",
                              "--no-report"], capsys)
    assert code == 0 and "PASSED" in out, out + err
    assert f"note: {fmu} is not the file that made the reference" in out
    fmu.unlink()
    code, out, err = run_cli(["regress", "paper", "--reference", str(ref), "--out", "gone", "--quiet"], capsys)
    assert code == 2 and "internal error" not in err and f"{fmu}: no such file" in err, err
    assert not (other / "gone").exists()


def test_two_fmus_of_one_name_both_fly_and_a_comma_in_a_path_is_given_whole(pd_fmu, tmp_path, capsys, fmus):
    first = copy_as(pd_fmu, tmp_path / "a,b" / "pd.fmu")
    second = rebuilt(pd_fmu, tmp_path / "c" / "pd.fmu")
    code, out, err = run_cli(["compare", "paper", "--controllers", "lqr", "--controllers", str(first),
                              "--controllers", str(second), "--out", str(tmp_path / "out"), *STOP], capsys)
    assert code == 0, err
    folder = Path(out.strip().splitlines()[-1])
    names = [f"pd-{sha256(f)[:8]}.fmu" for f in (first, second)]
    table = json.loads((folder / "table2.json").read_text())
    assert table["controllers"] == ["lqr", *names] and table["baseline"] == names[1]
    for name, fmu in zip(names, (first, second)):
        assert json.loads((folder / name / "run.json").read_text())["controller_fmu"] == str(fmu)
    # the same contents twice is the same controller, refused before anything is written
    twin = copy_as(pd_fmu, tmp_path / "d" / "pd.fmu")
    code, _, err = run_cli(["compare", "paper", "--controllers", f"hinf,{twin}", "--controllers", str(first),
                            "--out", str(tmp_path / "twice"), *STOP], capsys)
    assert code == 2 and "the same controller twice" in err and "identical files" in err
    assert not (tmp_path / "twice").exists()


@pytest.mark.parametrize("given", ["hinf,", ",hinf", "hinf,,lqr", " , "])
def test_an_empty_element_of_controllers_is_refused(given, capsys):
    with pytest.raises(SystemExit) as e:
        main(["compare", "paper", "--controllers", given])
    assert e.value.code == 2 and "an empty controller" in capsys.readouterr().err


def test_a_bad_fmu_is_one_error_without_the_usage_block_in_each_command(pd_fmu, tmp_path, capsys):
    bad = rewrite(pd_fmu, tmp_path / "bad.fmu", lambda root: remove(root, "q[9]"))
    ref = tmp_path / "r.csv"
    for argv, option in [(["run", "paper", "--controller", str(bad)], "--controller"),
                         (["compare", "paper", "--controllers", f"hinf,{bad}"], "--controllers"),
                         (["regress", "paper", "--controller", str(bad), "--update", "--reference", str(ref)],
                          "--controller")]:
        code, _, err = run_cli([*argv, "--out", str(tmp_path / "out"), "--quiet"], capsys)
        assert code == 2 and "usage:" not in err, err
        assert err.startswith(f"error: {option}") and "q: size: found 8 elements expected 9" in err, err
    assert not (tmp_path / "out").exists() and not ref.exists()


def test_the_default_baseline_without_w_infinity_is_the_last_controller(tmp_path, capsys, fmus):
    from cosim.api.compare import controllers_and_baseline
    assert controllers_and_baseline(["hinf", "lqr"])[1] == "lqr"
    assert controllers_and_baseline(["lqr", "hinf"])[1] == "hinf"
    assert controllers_and_baseline(["lqr", "winf", "hinf"])[1] == "winf"
    code, out, err = run_cli(["compare", "paper", "--controllers", "hinf,lqr", "--out", str(tmp_path), *STOP], capsys)
    assert code == 0, err
    table = json.loads((Path(out.strip().splitlines()[-1]) / "table2.json").read_text())
    assert table["baseline"] == "lqr"
    for row in table["rows"]:
        assert set(row) == {"index", "hinf", "lqr", "ratios"} and set(row["ratios"]) == {"hinf"}
        assert row["ratios"]["hinf"] == pytest.approx(row["hinf"] / row["lqr"], rel=1e-12)


CAMPAIGN = """
scenario = "paper"
stop_time = 0.4
runs = 2
controllers = ["winf", "{fmu}"]
{base}
[[factor]]
target = "{target}"
distribution = "uniform"
low = {low}
high = {high}
"""


def _campaign(tmp_path, fmu, target, low, high, base=""):
    path = tmp_path / "c.toml"
    path.write_text(CAMPAIGN.format(fmu=Path(fmu).as_posix(), target=target, low=low, high=high, base=base))
    return path


def test_a_campaign_factor_a_users_fmu_would_not_see_is_refused(pd_fmu, tmp_path, capsys):
    from cosim.campaign import definition
    no_ts = rewrite(pd_fmu, tmp_path / "no_ts.fmu", lambda root: remove(root, "Ts"))
    refused = [(pd_fmu, "controller.model.m_q", 2.2, 2.4, "", "factor[0].target", "takes no model parameters"),
               (pd_fmu, "plant.m_q", 2.2, 2.4, '[base]\n"controller.model.m_l" = 0.1', "base.controller.model.m_l",
                "takes no model parameters"),
               (no_ts, "controller.Ts", 0.002, 0.004, "", "factor[0].target", "no_ts.fmu declares no Ts")]
    for fmu, target, low, high, base, where, why in refused:
        out = tmp_path / "out"
        code, _, err = run_cli(["campaign", str(_campaign(tmp_path, fmu, target, low, high, base)), "--engine", "local",
                                "--out", str(out), "--quiet"], capsys)
        assert code == 2 and where in err and why in err and Path(fmu).name in err, err
        assert not out.exists()
    # what does reach every controller is accepted: the plant, and Ts where the FMU declares it
    for fmu, target, low, high in [(no_ts, "plant.m_q", 2.2, 2.4), (pd_fmu, "controller.Ts", 0.002, 0.004)]:
        assert definition.load(_campaign(tmp_path, fmu, target, low, high)).factors[0].target == target
    # and the laws' model copy, where no user's FMU flies
    (tmp_path / "laws.toml").write_text(_campaign(tmp_path, pd_fmu, "controller.model.m_q", 2.2, 2.4).read_text()
                                        .replace(f', "{Path(pd_fmu).as_posix()}"', ""))
    assert definition.load(tmp_path / "laws.toml").controllers == ["winf"]


def test_interfaces_md_says_which_commands_take_a_users_fmu_as_the_program_does(pd_fmu):
    """The commands the page says take your FMU accept a .fmu; those it says take the laws
    alone refuse one; and it links the input matrix and the feed-through a pythonfmu law needs."""
    from cosim.cli import parser
    text = (ROOT / "docs/interfaces.md").read_text()
    section = text[text.index('<a id="your-own-controller"></a>'):text.index('<a id="mission"></a>')]
    alone = [t for t in re.split(r"\.\s", " ".join(section.split())) if "laws alone" in t]
    assert alone and not any(re.search(r"`(run|compare|regress)`|campaign", t) for t in alone), alone
    for said in ("`run`", "`regress`", "`compare`", "campaigns"):
        assert said in section, said
    for argv in (["run", "paper", "--controller", str(pd_fmu)], ["compare", "paper", "--controllers", f"hinf,{pd_fmu}"],
                 ["regress", "paper", "--reference", "r.csv", "--controller", str(pd_fmu)]):
        parser().parse_args(argv)
    for command in ("stability", "stability-map", "export-ssp"):
        assert f"`{command}`" in section
    for argv in (["stability", "--controllers", str(pd_fmu)],
                 ["stability-map", "paper", "--x", "controller.Ts=0.002:0.004:2", "--y", "plant.m_q=2:3:2",
                  "--controllers", str(pd_fmu)], ["export-ssp", "paper", "--controller", str(pd_fmu)]):
        with pytest.raises(SystemExit):
            parser().parse_args(argv)
    assert re.search(r"\]\(model\.md#input-matrix\)", section)   # the link to it
    assert "A pythonfmu controller must therefore recompute `Gamma` when it is asked for it" in " ".join(section.split())


def test_baseline_given_as_the_path_of_an_fmu_flown_names_that_fmu(pd_fmu, tmp_path):
    """--baseline takes what --controllers took: an FMU's path, whatever name the comparison
    gives it (two of one file name are named by their digests, which a user cannot know)."""
    from cosim.api.compare import controllers_and_baseline
    first = copy_as(pd_fmu, tmp_path / "a" / "pd.fmu")
    second = rebuilt(pd_fmu, tmp_path / "b" / "pd.fmu")
    controllers, baseline = controllers_and_baseline(["lqr", str(first), str(second)], baseline=str(first))
    assert baseline == f"pd-{sha256(first)[:8]}.fmu" and baseline == controllers[1]
    assert controllers_and_baseline(["winf", str(second)], baseline=str(second))[1] == "pd.fmu"
    with pytest.raises(Exception, match="not among the controllers flown"):
        controllers_and_baseline(["winf", str(first)], baseline=str(second))
