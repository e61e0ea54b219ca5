"""documentation/index.html inside each FMU (FMI 2.0 2.2.6, FMI 3.0 2.5: the documentation's entry point):
what the FMU is, what it implements, its interfaces and platforms, and a table of its
variables with units, start values and descriptions. Made from the FMU's own
modelDescription.xml, so the page and the description cannot disagree."""
from html import escape
import re
import xml.etree.ElementTree as ET

from .. import __version__

PAPER = ('"Robust optimal nonlinear control strategies for an aerial manipulator" (a quadrotor '
         'carrying a 3-joint arm, 9 degrees of freedom, flown by a nonlinear H-infinity and a '
         'nonlinear W-infinity controller)')
ELEMENT = re.compile(r"^(.*)\[(\d+)\]$")
STYLE = ("body{font-family:sans-serif;max-width:60em;margin:2em auto;line-height:1.4}"
         "table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:2px 6px;vertical-align:top}"
         "th{background:#eee;text-align:left}code{font-size:95%}")


def _groups(variables):
    """Scalars grouped into arrays: [(base name, [ScalarVariable elements])], in order."""
    groups = []
    for v in variables:
        m = ELEMENT.match(v.get("name"))
        base = m.group(1) if m else v.get("name")
        if groups and m and groups[-1][0] == base:
            groups[-1][1].append(v)
        else:
            groups.append((base, [v]))
    return groups


def _type_of(v):
    return next(iter(v))


def _joined(values):
    """One value, or one per element when they differ."""
    values = [x for x in values if x is not None]
    if not values:
        return ""
    return values[0] if len(set(values)) == 1 else ", ".join(values)


def _variable_row(base, elements):
    first = elements[0]
    name = base if len(elements) == 1 and not ELEMENT.match(first.get("name")) else f"{base}[1..{len(elements)}]"
    types = [_type_of(v) for v in elements]
    unit = _joined([t.get("unit") for t in types])
    start = _joined([t.get("start") for t in types])
    vrs = [int(v.get("valueReference")) for v in elements]
    vr = str(vrs[0]) if len(vrs) == 1 else f"{vrs[0]}..{vrs[-1]}"
    cells = [f"<code>{escape(name)}</code>", escape(first.get("causality", "local")),
             escape(first.get("variability", "continuous")), escape(types[0].tag), escape(unit),
             escape(start), vr, escape(first.get("description", ""))]
    return "<tr>" + "".join(f"<td>{c}</td>" for c in cells) + "</tr>"


def _fmi3_row(v):
    """An FMI 3.0 variable: its type is its tag, its attributes on itself, an array its <Dimension>s."""
    dims = [d.get("start") or f"[{d.get('valueReference')}]" for d in v.findall("Dimension")]
    name = v.get("name") + (f"[{','.join(dims)}]" if dims else "")
    start = ", ".join(v.get("start", "").split())
    cells = [f"<code>{escape(name)}</code>", escape(v.get("causality", "local")),
             escape(v.get("variability", "continuous")), escape(v.tag), escape(v.get("unit", "")),
             escape(start), escape(v.get("valueReference")), escape(v.get("description", ""))]
    return "<tr>" + "".join(f"<td>{c}</td>" for c in cells) + "</tr>"


def documentation_html(model_description_xml, platforms):
    """The page's text, from an FMI 2.0 or 3.0 description; platforms: the binaries/ folders
    the archive holds."""
    md = ET.fromstring(model_description_xml)
    name = md.get("modelName")
    interfaces = [e.tag for e in md if e.tag in ("ModelExchange", "CoSimulation")]
    experiment = md.find("DefaultExperiment")
    variables = list(md.find("ModelVariables"))
    fmi3 = md.get("fmiVersion").startswith("3")
    token = md.get("instantiationToken") if fmi3 else md.get("guid")
    rows = "\n".join(_fmi3_row(v) for v in variables) if fmi3 else \
        "\n".join(_variable_row(base, els) for base, els in _groups(variables))
    arrays = ("An array's size is in brackets, <code>q[9]</code>; its start values are listed element by element."
              if fmi3 else "An array <code>x[1..n]</code> is n scalar variables <code>x[1]</code> to "
              "<code>x[n]</code> with consecutive value references; a start value listed once holds for every element.")
    step = "" if experiment is None else \
        f"<li>Default experiment: stop time {escape(experiment.get('stopTime'))} s, step {escape(experiment.get('stepSize'))} s</li>"
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{escape(name)}: uam-cosim FMU</title>
<style>{STYLE}</style></head>
<body>
<h1>{escape(name)}</h1>
<p>{escape(md.get("description", ""))}</p>
<p>Part of uam-cosim {escape(__version__)}, a co-simulation of the aerial manipulator of {escape(PAPER)}.
The plant, each controller and the mission are separate FMUs; a master connects the
controller's output <code>Gamma</code> to the plant's input, and the plant's <code>q</code>,
<code>qd</code> and the mission's references to the controller.</p>
<ul>
<li>FMI {escape(md.get("fmiVersion"))}: {escape(", ".join(interfaces))}</li>
<li>{"Instantiation token" if fmi3 else "GUID"} <code>{escape(token)}</code>, made by {escape(md.get("generationTool", ""))}</li>
<li>Binaries: {escape(", ".join(platforms) or "none")}; <code>sources/</code> holds the C to build it for any other platform</li>
{step}
</ul>
<h2>Variables</h2>
<p>Units are SI. {arrays}</p>
<table>
<tr><th>Name</th><th>Causality</th><th>Variability</th><th>Type</th><th>Unit</th><th>Start</th><th>Value reference</th><th>Description</th></tr>
{rows}
</table>
</body></html>
"""
