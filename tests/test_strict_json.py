"""Every JSON the project writes is strict (docs/faults.md#how-results-are-written): a value that
is not finite is null, never the bare NaN or Infinity strict parsers refuse; Table 2 prints a
ratio it has not got as n/a with the reason, never inf."""
import json
import math
import re

import numpy as np
import pytest

from cosim.cli import main
from cosim.results.folders import write_json
from cosim.results.table2 import table2
import broken_controllers

pytest.importorskip("pythonfmu", reason="the test extra (pip install -e '.[test]') has pythonfmu")


def strict(text):
    def refuse(constant):
        raise ValueError(f"not strict JSON: {constant}")
    return json.loads(text, parse_constant=refuse)


def _indexes(value):
    return {"ISE": {n: 1.0 for n in ("psi", "x", "y", "z", "b1", "b2", "b3")}, "IADU": value}


def _ratio_cell(markdown):
    """The IADU row's first ratio: the cell after the two controllers' values."""
    line = next(x for x in markdown.splitlines() if x.startswith("| IADU "))
    return line.split("|")[4].strip()


def test_write_json_writes_null_where_a_value_is_not_finite(tmp_path):
    write_json(tmp_path / "x.json", {"a": math.nan, "b": [np.inf, -math.inf, 1.5], "c": np.float64("nan"),
                                     "d": np.array([np.nan, 2.0]), "e": {"f": np.float32(np.inf)}, "n": np.int64(3)})
    assert strict((tmp_path / "x.json").read_text()) == {"a": None, "b": [None, None, 1.5], "c": None,
                                                          "d": [None, 2.0], "e": {"f": None}, "n": 3}


@pytest.mark.parametrize("base", [math.nan, 0.0, math.inf])
def test_a_ratio_against_a_baseline_without_a_finite_positive_index_is_null_and_n_a(tmp_path, base):
    t = table2({"hinf": _indexes(2.0), "winf": _indexes(base)})
    iadu = next(r for r in t.rows() if r["index"] == "IADU")
    assert math.isnan(iadu["ratios"]["hinf"]) and math.isnan(iadu["ratio"])
    write_json(tmp_path / "table2.json", {"rows": t.rows()})
    row = next(r for r in strict((tmp_path / "table2.json").read_text())["rows"] if r["index"] == "IADU")
    assert row["ratios"] == {"hinf": None} and row["ratio"] is None
    assert _ratio_cell(t.markdown()) == f"n/a (baseline's index is {base:g})"


def test_a_flight_whose_index_overflows_writes_strict_json_and_no_inf_ratio(tmp_path, capsys, fmus):
    """A user's FMU commanding 1e300: the link makes it inf, the plant refuses it (a divergence),
    and the run's IADU is infinite."""
    huge = broken_controllers.build(tmp_path, ("HugeController",))["HugeController"]
    (tmp_path / "hold.toml").write_text(broken_controllers.HOLD)
    code = main(["compare", str(tmp_path / "hold.toml"), "--controllers", f"winf,{huge}", "--out",
                 str(tmp_path / "out"), "--quiet", "--no-figures", "--no-report"])
    out = capsys.readouterr()
    assert code == 1, out.err
    (folder,) = (tmp_path / "out").iterdir()
    mine = next(m for m in map(lambda p: strict(p.read_text()), folder.glob("*/run.json")) if m["status"] == "diverged")
    assert mine["indexes"]["IADU"] is None and mine["indexes"]["ISE"]["x"] > 0
    rows = strict((folder / "table2.json").read_text())["rows"]
    iadu = next(r for r in rows if r["index"] == "IADU")
    assert list(iadu["ratios"].values()) == [None]
    assert _ratio_cell((folder / "table2.md").read_text()) == "n/a (index is inf)"
    # its report: the page's data, which JSON.parse reads (one NaN would blank every plot), and
    # the infinite index shown as n/a, not None
    assert main(["report", str(folder)]) == 0, capsys.readouterr().err
    page = (folder / "report.html").read_text()
    data = re.search(r'<script type="application/json" id="report-data">(.*?)</script>', page, re.S).group(1)
    assert strict(data)["figures"]
    cells = re.findall(r'<td data-index="IADU" data-controller="[^"]*" data-kind="(?:value|ratio)">([^<]*)</td>', page)
    assert cells and "None" not in page.split('id="table2"')[1].split("</table>")[0], cells
    assert "n/a" in cells, cells


def test_dumps_passes_its_options_on_and_refuses_what_its_walk_does_not_reach():
    """dumps is json.dumps of the walked value: its options (indent, sort_keys, ...) reach the
    encoder, and a non-finite value the walk cannot see (one a `default` hook makes) is an error,
    never a bare NaN in a file."""
    from cosim.results.strict_json import dumps
    assert dumps({"b": [1.0, math.nan], "a": np.float32(2.5)}, indent=1, sort_keys=True) == \
        json.dumps({"a": 2.5, "b": [1.0, None]}, indent=1, sort_keys=True)

    class Reading:
        pass
    with pytest.raises(ValueError, match="not JSON compliant"):
        dumps({"r": Reading()}, default=lambda o: math.nan)
