"""documentation/index.html inside each FMU (cosim/fmubuild/documentation.py) names every
variable of the FMU's own modelDescription.xml with its causality, type, unit, start value and
value reference, and says what the FMU implements."""
from html.parser import HTMLParser
import re
import xml.etree.ElementTree as ET
import zipfile

import pytest

NAMES = ("plant", "hinf", "winf", "lqr", "mission")


class _Table(HTMLParser):
    """The text of each <td> of each <tr>, and the page's whole text."""

    def __init__(self):
        super().__init__()
        self.rows, self.text, self._cell = [], [], None

    def handle_starttag(self, tag, attrs):
        if tag == "tr":
            self.rows.append([])
        elif tag == "td":
            self._cell = []

    def handle_endtag(self, tag):
        if tag == "td":
            self.rows[-1].append("".join(self._cell))
            self._cell = None

    def handle_data(self, data):
        self.text.append(data)
        if self._cell is not None:
            self._cell.append(data)


def _page(fmu):
    with zipfile.ZipFile(fmu) as z:
        md = ET.fromstring(z.read("modelDescription.xml"))
        parser = _Table()
        parser.feed(z.read("documentation/index.html").decode("utf-8"))
        binaries = sorted({n.split("/")[1] for n in z.namelist() if n.startswith("binaries/")})
    return md, parser, binaries


def _elements(name):
    """'x[1..3]' -> ['x[1]', 'x[2]', 'x[3]']; a scalar's name as it is."""
    m = re.fullmatch(r"(.*)\[1\.\.(\d+)\]", name)
    return [f"{m.group(1)}[{i}]" for i in range(1, int(m.group(2)) + 1)] if m else [name]


def _split(cell, n):
    """A cell that lists one value for all elements or one per element."""
    values = cell.split(", ") if cell else [None]
    return values * n if len(values) == 1 else values


@pytest.mark.parametrize("name", NAMES)
def test_the_page_lists_every_variable_as_the_model_description_declares_it(fmus, name):
    md, page, _ = _page(fmus[name])
    declared = {v.get("name"): v for v in md.find("ModelVariables")}
    listed = {}
    for row in page.rows[1:]:
        names = _elements(row[0])
        units, starts = _split(row[4], len(names)), _split(row[5], len(names))
        first_vr = int(row[6].split("..")[0])
        for k, (n, unit, start) in enumerate(zip(names, units, starts)):
            listed[n] = (row[1], row[3], unit, start, first_vr + k)
    assert list(listed) == list(declared)              # all of them, in the description's order
    for n, v in declared.items():
        t = next(iter(v))
        assert listed[n] == (v.get("causality"), t.tag, t.get("unit"), t.get("start"),
                             int(v.get("valueReference"))), n


@pytest.mark.parametrize("name", NAMES)
def test_the_page_names_the_paper_the_interfaces_the_guid_and_the_binaries(fmus, name):
    md, page, binaries = _page(fmus[name])
    text = " ".join("".join(page.text).split())
    assert "Robust optimal nonlinear control strategies for an aerial manipulator" in text
    assert md.get("guid") in text and md.get("description") in text
    interfaces = [e.tag for e in md if e.tag in ("ModelExchange", "CoSimulation")]
    assert f"FMI 2.0: {', '.join(interfaces)}" in text
    listed = re.search(r"Binaries: (.*?); sources/", text).group(1).split(", ")
    assert sorted(listed) == binaries                    # as the archive holds them


@pytest.mark.parametrize("name", NAMES)
def test_an_fmi3_twin_s_page_lists_its_variables_with_their_types_and_dimensions(fmi3_fmus, name):
    md, page, binaries = _page(fmi3_fmus[name])
    declared = list(md.find("ModelVariables"))
    assert len(page.rows) - 1 == len(declared)
    for row, v in zip(page.rows[1:], declared):
        dims = "".join(f"[{d.get('start')}]" for d in v.findall("Dimension"))
        assert row[0] == v.get("name") + dims
        assert (row[1], row[3], row[4], row[6]) == (v.get("causality", "local"), v.tag, v.get("unit", ""),
                                                    v.get("valueReference"))
        assert row[5].split(", ") == (v.get("start", "").split() or [""])
    text = " ".join("".join(page.text).split())
    assert f"Instantiation token {md.get('instantiationToken')}" in text and "FMI 3.0: " in text
    assert re.search(r"Binaries: (.*?); sources/", text).group(1).split(", ") == binaries
