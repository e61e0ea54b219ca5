"""report.html without a browser: the replay's kinematics are the plant's (its end effector is
the plant's p_ee output), the report is written by every command that flies unless
--no-report, `uam-cosim report` replaces only a report of ours, a missing plotly costs the
report and nothing else, a diverged run says when and why, the optional video."""
import html
import json
import re
import shutil
import sys

import casadi as ca
import numpy as np
import pyarrow.parquet as pq
import pytest

from cosim import api, model
from cosim.cli import main
from cosim.columns import EE, STATE
from cosim.parameters import parameter_vector
from cosim.report import video
from cosim.report.kinematics import poses, rotor_geometry
from cosim.report.writer import ours
from scenarios import HOVER, make

SHORT = dict(stop_time=0.5, figures=False, log=lambda line: None)


@pytest.fixture(scope="module")
def flown(tmp_path_factory, fmus):
    """A short hinf run on the paper mission, its report written."""
    return api.fly("paper", "hinf", tmp_path_factory.mktemp("run"), **SHORT)


def test_the_replays_end_effector_is_the_plants_p_ee_output(flown):
    """The poses come from model.py's frames: mapped over the flown samples (in memory, full
    precision) they give the end effector the plant FMU reported, to round-off."""
    data = flown.result.data
    got = poses(data[:, STATE][:, :9], parameter_vector())["arm"][:, 3]
    assert np.abs(data[:, EE]).max() > 0.1                 # a real position, not zeros
    assert np.abs(got - data[:, EE]).max() < 1e-12


@pytest.mark.parametrize("changes", [{}, {"alpha_T": [0.3], "l": [0.45]}])
def test_the_rotor_hubs_and_axes_rebuild_the_rotor_matrix(changes):
    """Each hub sits in the body's plane at the distance l, a quarter turn from the next, and
    hub x axis plus the drag about body z gives back the plant's rotor matrix column."""
    from cosim.parameters import parameter_values
    p = parameter_vector(**changes)
    l = parameter_values(**changes)["l"][0]
    hubs, axes = (np.asarray(x) for x in rotor_geometry(ca.DM(p)))
    N = np.asarray(ca.Function("N", [], [model.rotor_matrix(ca.DM(p))])()["o0"])
    assert np.allclose(hubs[2], 0) and np.allclose(np.linalg.norm(hubs, axis=0), l)
    assert np.allclose(np.linalg.norm(axes, axis=0), 1)
    for i in range(4):
        assert np.allclose(np.cross(hubs[:, i], axes[:, i]) + [0, 0, N[2, i]], N[0:3, i], atol=1e-12)
        assert np.allclose(axes[:, i], N[3:6, i] / np.linalg.norm(N[3:6, i]))
        assert abs(np.dot(hubs[:, i], hubs[:, (i + 1) % 4])) < 1e-12


def test_a_run_writes_its_report_with_its_indexes_and_settings(flown):
    page = (flown.folder / "report.html").read_text()
    assert ours(flown.folder / "report.html")
    assert "https://" not in re.sub(r"<script>.*?</script>", "", page, flags=re.S)   # nothing to fetch
    cells = dict(re.findall(r'data-index="([^"]+)" data-controller="hinf" data-kind="value" data-value="([^"]+)"', page))
    assert float(cells["IADU"]) == flown.indexes["IADU"]
    assert float(cells["ISE x"]) == flown.indexes["ISE"]["x"]
    assert 'class="status-completed">completed' in page
    for name in ("run.json", "timeseries.csv"):
        assert f'href="{name}"' in page


def test_no_report_writes_none_and_the_report_command_makes_it(tmp_path, capsys):
    code = main(["run", "paper", "--controller", "winf", "--out", str(tmp_path), "--stop-time", "0.2", "--quiet",
                 "--no-figures", "--no-report"])
    folder = next(tmp_path.iterdir())
    assert code == 0 and not (folder / "report.html").exists()
    capsys.readouterr()
    assert main(["report", str(folder)]) == 0
    assert capsys.readouterr().out.strip() == str(folder / "report.html")
    assert ours(folder / "report.html")
    (folder / "report.html").write_text((folder / "report.html").read_text().replace("</h1>", "</h1>an-older-report-marker"))
    assert main(["report", str(folder)]) == 0                   # ours: made again
    assert ours(folder / "report.html") and "an-older-report-marker" not in (folder / "report.html").read_text()


def test_the_report_command_refuses_a_report_html_it_did_not_write(flown, tmp_path, capsys):
    folder = shutil.copytree(flown.folder, tmp_path / "run")
    mine = "<html><body>my own notes</body></html>"
    (folder / "report.html").write_text(mine)
    before = sorted(p.name for p in folder.iterdir())
    for extra in ([], ["--video", "replay.gif"]):     # nor is a video made beside it
        assert main(["report", str(folder), *extra]) == 2
        err = capsys.readouterr().err
        assert "was not written by uam-cosim" in err and str(folder / "report.html") in err
        assert (folder / "report.html").read_text() == mine
        assert sorted(p.name for p in folder.iterdir()) == before


def test_the_report_command_refuses_a_folder_that_is_not_a_results_folder(tmp_path, capsys):
    (tmp_path / "notes.txt").write_text("x")
    assert main(["report", str(tmp_path)]) == 2
    assert "is not a results folder of this tool" in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notes.txt"]


def test_without_plotly_the_run_is_kept_and_the_report_is_one_problem(tmp_path, monkeypatch, capsys):
    for name in [m for m in sys.modules if m == "plotly" or m.startswith("plotly.")]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, "plotly", None)       # import plotly raises ImportError
    code = main(["run", "paper", "--controller", "hinf", "--out", str(tmp_path), "--stop-time", "0.2", "--quiet",
                 "--no-figures"])
    err = capsys.readouterr().err.strip().splitlines()
    folder = next(tmp_path.iterdir())
    assert code == 4
    assert [line for line in err if line.startswith("error:")] == [
        f"error: {folder / 'report.html'}: not written (plotly is not installed: pip install plotly); "
        "the rest of the folder is written"]
    assert sorted(p.name for p in folder.iterdir()) == ["run.json", "timeseries.csv"]


def test_a_diverged_run_is_shown_as_diverged_with_its_time_and_reason(tmp_path):
    s = make(dict(HOVER, disturbance=[{"start": 0.2, "z": -1e6}]))
    flight = api.fly(s, "hinf", tmp_path, figures=False, log=lambda line: None)
    assert flight.status == "diverged"
    page = (flight.folder / "report.html").read_text()
    assert 'class="status-diverged">diverged' in page
    assert html.escape(flight.result.divergence) in page
    scene = json.loads(re.search(r'<script type="application/json" id="report-data">(.*?)</script>', page,
                                 re.S).group(1).replace("<\\/", "</"))["scene"]
    (run,) = scene["runs"]
    assert run["status"] == "diverged" and run["reason"] == flight.result.divergence
    assert run["until"] == pytest.approx(flight.result.data[-1, 0])


def test_a_video_is_a_gif_anywhere_and_an_mp4_only_with_ffmpeg(flown, monkeypatch, capsys):
    assert main(["report", str(flown.folder), "--video", "replay.gif"]) == 0
    gif = flown.folder / "replay.gif"
    assert gif.read_bytes()[:6] in (b"GIF87a", b"GIF89a")
    assert 'href="replay.gif"' in (flown.folder / "report.html").read_text()
    assert main(["report", str(flown.folder), "--video", "replay.gif"]) == 2       # never over a file
    assert "already exists" in capsys.readouterr().err
    if shutil.which("ffmpeg"):
        assert main(["report", str(flown.folder), "--video", "replay.mp4"]) == 0
        assert (flown.folder / "replay.mp4").read_bytes()[4:8] == b"ftyp"          # an MP4 container
        (flown.folder / "replay.mp4").unlink()
    monkeypatch.setattr(shutil, "which", lambda name: None)
    assert main(["report", str(flown.folder), "--video", "replay.mp4"]) == 2
    assert f"needs ffmpeg, which is not installed (apt-get install {video.FFMPEG_PACKAGE})" in capsys.readouterr().err
    assert not (flown.folder / "replay.mp4").exists()


def test_a_campaign_folder_gets_a_report_of_its_summary(tmp_path, capsys):
    from campaign_files import LOCAL, tiny
    code = main(["campaign", str(tiny(tmp_path)), "--out", str(tmp_path / "out"), *LOCAL])
    folder = next((tmp_path / "out").iterdir())
    assert code == 0
    page = (folder / "report.html").read_text()
    summary = json.loads((folder / "summary.json").read_text())
    assert "Campaign tiny" in page and f"{summary['runs']} runs of {summary['samples']} samples." in page
    assert 'href="runs.parquet"' in page
    data = json.loads(re.search(r'<script type="application/json" id="report-data">(.*?)</script>', page,
                                re.S).group(1).replace("<\\/", "</"))
    (spread,) = data["figures"]
    boxes = [t for t in spread["figure"]["data"] if t["yaxis"] == "y8"]      # IADU, Table 2's last row
    rows = pq.read_table(folder / "runs.parquet").to_pylist()
    assert {b["legendgroup"]: b["y"] for b in boxes} == {c: [r["IADU"] for r in rows if r["controller"] == c]
                                                        for c in ("hinf", "winf")}


def test_the_page_shows_no_folder_of_this_machine_and_whole_numbers_as_integers(flown):
    """The report travels with its folder: it names the folder and the scenario, never where
    they are on this machine (run.json keeps that); the link's baud reads 115200, not 115200.0."""
    from cosim.scenario import BUILT_IN
    page = (flown.folder / "report.html").read_text()
    text = re.sub(r"<script[^>]*>.*?</script>", "", page, flags=re.S)
    meta = json.loads((flown.folder / "run.json").read_text())
    assert str(BUILT_IN) in meta["scenario"]["source"] and meta["link"]["baud"] == 115200.0
    for folder in (flown.folder.parent, BUILT_IN):
        assert str(folder) not in text
    assert flown.folder.name in text and "(built-in paper)" in text
    (link,) = re.findall(r"<td>(lock-step [^<]*)</td>", text)
    assert link == "lock-step 115200"


def test_a_regress_report_shows_regress_json_s_verdict_and_counts(tmp_path):
    """The verdict line is read from the page, not from stdout: PASSED with every signal for
    the same flight, FAILED with regress.json's count of signals inside their tube for a 1 %
    heavier body; the worst signals' table is regress.json's, in its order."""
    from cosim.scenario import resolve
    ref = tmp_path / "paper-hinf.csv"
    flight = ["--controller", "hinf", "--quiet", "--stop-time", "0.3", "--no-figures"]
    assert main(["regress", "paper", "--reference", str(ref), "--update", "--out", str(tmp_path / "made"), *flight]) == 0
    heavier = tmp_path / "heavier.toml"
    heavier.write_text(resolve("paper").read_text().replace("ground_contact = true",
                                                            f"ground_contact = true\nm_q = {2.24 * 1.01!r}"))
    for scenario, code, verdict in (("paper", 0, "PASSED"), (str(heavier), 5, "FAILED")):
        out = tmp_path / verdict
        assert main(["regress", scenario, "--reference", str(ref), "--out", str(out), *flight[:3]]) == code
        (folder,) = out.iterdir()
        result = json.loads((folder / "regress.json").read_text())
        page = (folder / "report.html").read_text()
        line = re.search(r'<p id="regress-verdict" class="([^"]+)">([^<]*)</p>', page)
        inside = sum(s["passed"] for s in result["signals"])
        assert line.group(2).startswith(f"{verdict}: {inside} of {len(result['signals'])} signals inside their tube")
        assert line.group(1) == ("status-completed" if verdict == "PASSED" else "status-failed")
        assert (inside == len(result["signals"])) == (verdict == "PASSED") and inside > 0
        table = page[line.end():page.index("</table>", line.end())]
        assert re.findall(r"<tr><td>([^<]+)</td>", table) == [s["name"] for s in result["signals"][:12]]


def _rpy(phi, theta, psi):
    """docs/model.md's body-to-inertial rotation R = Rz(psi) Ry(theta) Rx(phi), built by hand."""
    c, s = np.cos, np.sin
    rx = np.array([[1, 0, 0], [0, c(phi), -s(phi)], [0, s(phi), c(phi)]])
    ry = np.array([[c(theta), 0, s(theta)], [0, 1, 0], [-s(theta), 0, c(theta)]])
    rz = np.array([[c(psi), -s(psi), 0], [s(psi), c(psi), 0], [0, 0, 1]])
    return rz @ ry @ rx


@pytest.mark.parametrize("attitude", [(0.4, 0, 0), (0, -0.3, 0), (0, 0, 1.1), (0.35, -0.25, 2.2)],
                         ids=["rolled", "pitched", "yawed", "all"])
def test_the_replay_turns_the_vehicle_as_the_model_s_euler_convention_does(attitude):
    """Against a rotation built by hand from docs/model.md (not model.py, which the replay's
    poses share with the plant): the body's rotation, and every drawn point (rotor hubs, arm,
    end effector) is the body position plus R times where it sits on the vehicle at rest. A
    transposed rotation draws a rolled or yawed vehicle turned the other way."""
    p = parameter_vector()
    position, arm = np.array([0.7, -1.2, 2.0]), np.array([0.5, -0.6, 0.9])
    tilted = poses(np.concatenate([attitude, position, arm])[None, :], p)
    level = poses(np.concatenate([[0, 0, 0], [0, 0, 0], arm])[None, :], p)    # the vehicle's own frame
    R = _rpy(*attitude)
    assert np.abs(tilted["R"][0] - R).max() < 1e-12
    for key in ("hubs", "arm"):
        assert np.abs(tilted[key][0] - (position + level[key][0] @ R.T)).max() < 1e-12, key
    assert np.abs(tilted["axes"][0] - level["axes"][0] @ R.T).max() < 1e-12
    if attitude == (0.4, 0, 0):       # rolled right (positive about x): the +y side of the body rises
        side = level["hubs"][0][np.argmax(level["hubs"][0][:, 1])]
        assert side[1] > 0.1 and (R @ side)[2] > 0.1
