"""The controller names, the DOF names and the parameter-set names each have one source
(cosim.tuning.CONTROLLERS, cosim.columns.Q_NAMES, cosim.parameters.PARAMETER_SETS) that the
rest of the package reads, so adding or renaming one cannot leave a stale copy behind."""
from pathlib import Path
import re

from cosim import cli, columns, parameters, scenario, tuning

ROOT = Path(__file__).resolve().parents[1]
# A literal list of them: the names side by side, in either order.
COPIES = {
    "cosim/tuning/__init__.py": re.compile(r"""["']hinf["']\s*,\s*["']winf["']|["']winf["']\s*,\s*["']hinf["']"""),
    "cosim/parameters.py": re.compile(r"""["']table1-literal["']"""),
    "cosim/columns.py": re.compile(r"""["']phi["']\s*,\s*["']theta["']"""),
}


def test_no_module_holds_a_copy_of_the_name_lists():
    for path in sorted((ROOT / "cosim").rglob("*.py")):
        rel = path.relative_to(ROOT).as_posix()
        text = path.read_text()
        for source, pattern in COPIES.items():
            if rel != source:
                assert not pattern.search(text), f"{rel} lists names that {source} owns"


def _choices(command, option):
    sub = next(a for a in cli.parser()._actions if a.dest == "command").choices[command]
    return next(a for a in sub._actions if option in a.option_strings).choices


def test_the_command_line_offers_the_sources_names():
    for command in ("run", "export-ssp"):
        assert tuple(_choices(command, "--controller")) == tuning.CONTROLLERS
    assert tuple(_choices("stability", "--controllers")) == tuning.CONTROLLERS
    assert tuple(_choices("stability", "--parameter-set")) == tuple(parameters.PARAMETER_SETS)


def test_scenario_reads_the_dof_names_from_the_columns():
    assert tuple(scenario.Q_NAMES) == tuple(columns.Q_NAMES)
