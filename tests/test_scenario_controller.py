"""A scenario's [controller] name is the controller `run` and `export-ssp` use when the
command line names none; --controller still wins."""
import json
from pathlib import Path
import zipfile

import pytest

from cosim.cli import main
from cosim.laws.registry import NAMES as CONTROLLERS

PAPER = Path(__file__).resolve().parents[1] / "cosim" / "scenarios" / "paper.toml"


def _naming(tmp_path, controller):
    """The paper scenario, its [controller] naming `controller` (paper.toml names none: winf)."""
    text = PAPER.read_text()
    assert "[controller]\nTs = 0.004\n\n" in text
    path = tmp_path / f"names-{controller}.toml"
    path.write_text(text.replace("[controller]\nTs = 0.004", f'[controller]\nTs = 0.004\nname = "{controller}"'))
    return str(path)


def _ssp_controller(path):
    with zipfile.ZipFile(path) as z:
        ssd = z.read("SystemStructure.ssd").decode()
        fmus = {n for n in z.namelist() if n.endswith(".fmu")}
    return {c for c in CONTROLLERS if f"resources/{c}.fmu" in fmus and f'Component name="{c}"' in ssd}


def test_run_flies_the_scenarios_controller(tmp_path, capsys):
    assert main(["run", _naming(tmp_path, "hinf"), "--stop-time", "0.1", "--out", str(tmp_path / "r"),
                 "--quiet", "--no-figures"]) == 0
    folder = Path(capsys.readouterr().out.strip().splitlines()[-1])
    assert folder.name.startswith("paper-hinf-")
    assert json.loads((folder / "run.json").read_text())["controller"] == "hinf"


@pytest.mark.parametrize("option, expected", [([], "hinf"), (["--controller", "winf"], "winf")])
def test_export_ssp_exports_the_scenarios_controller_unless_told(tmp_path, capsys, option, expected):
    out = tmp_path / "loop.ssp"
    assert main(["export-ssp", _naming(tmp_path, "hinf"), *option, "--out", str(out)]) == 0
    assert _ssp_controller(out) == {expected}


def test_help_says_where_the_default_comes_from(capsys):
    for command in ("run", "export-ssp"):
        with pytest.raises(SystemExit):
            main([command, "--help"])
        assert "default: the scenario's [controller] name" in " ".join(capsys.readouterr().out.split())
