"""report.html assembled: the run's settings and status, Table 2 (or a campaign's summary, a
regression's signals), the time series, the replay and the raw files, with plotly.js and our
two scripts inlined so the page opens from disk with no network."""
import datetime
from html import escape
import re
from importlib import resources
from pathlib import Path

GENERATOR = "uam-cosim report"     # the mark of a report this tool wrote (writer.py's rule)

STYLE = """
body { font-family: system-ui, sans-serif; margin: 1.2em 2em; color: #222; }
h1 { font-size: 1.5em; } h2 { font-size: 1.2em; margin-top: 1.6em; border-bottom: 1px solid #ddd; }
table { border-collapse: collapse; margin: 0.5em 0; font-size: 0.92em; }
td, th { border: 1px solid #ccc; padding: 3px 8px; text-align: right; } th { background: #f3f3f3; }
td:first-child, th:first-child { text-align: left; }
.status-completed { color: #176317; } .status-diverged, .status-failed { color: #b00; font-weight: bold; }
#replay-views { display: grid; grid-template-columns: repeat(auto-fit, minmax(380px, 1fr)); gap: 8px; }
.replay-view { height: 480px; border: 1px solid #eee; }
#replay-bar { display: flex; align-items: center; gap: 10px; margin: 8px 0; }
#replay-track { position: relative; flex: 1; } #replay-time { width: 100%; }
#replay-events { position: relative; height: 10px; }
.event-tick { position: absolute; top: 0; width: 2px; height: 10px; background: #d62728; }
#replay-event-list button { margin: 2px 6px 2px 0; font-size: 0.85em; }
.figure { width: 100%; } .note { color: #666; font-size: 0.9em; }
"""


def script(text):
    """Text safe inside a <script> element: no '</script' closes it early ('<\\/' means '</' in
    the strings and regular expressions where such text can stand)."""
    return re.sub("</(script)", r"<\\/\1", text, flags=re.IGNORECASE)


def plain_json(value):
    """The page's data, read by JSON.parse: strict (null where a value is not finite, a gap in a
    plot), since one NaN or Infinity would leave every plot and the replay blank."""
    from ..results.strict_json import dumps
    return dumps(value, separators=(",", ":"))


def number(v, digits=4):
    """A value as the page shows it; n/a where JSON has null (an index or ratio not finite)."""
    if v is None:
        return "n/a"
    return f"{v:.{digits}g}" if isinstance(v, (int, float)) else escape(str(v))


def plain(v):
    """A setting as text: a whole float as an integer (run.json's baud 9600.0 reads 9600)."""
    return str(int(v)) if isinstance(v, float) and v.is_integer() else str(v)


def source_name(source):
    """Where a scenario came from, without this machine's folders: a built-in's name, or the
    file's name (run.json keeps its whole path)."""
    from ..scenario import BUILT_IN
    text = str(source)
    path = Path(text)
    if not path.is_absolute() and len(path.parts) < 2:
        return text
    return f"built-in {path.stem}" if path.parent == BUILT_IN else path.name


def cell(v, digits=4, **attributes):
    """A table cell; a number keeps its full value in data-value (what the report's test reads)."""
    attrs = "".join(f' data-{k}="{escape(str(a))}"' for k, a in attributes.items())
    if isinstance(v, (int, float)) and not isinstance(v, bool):
        attrs += f' data-value="{v!r}"'
    return f"<td{attrs}>{number(v, digits)}</td>"


def table2_html(table2, labels):
    """table2.json as a table: each controller's index, its ratio to the baseline, the paper's ratio."""
    rows = table2.get("rows") or []
    if not rows:
        return '<p class="note">No Table 2: not every run has its indexes (see the status above).</p>'
    controllers, baseline = [str(c) for c in table2["controllers"]], str(table2["baseline"])
    compared = [c for c in controllers if c != baseline]
    paper = "paper_ratio" in rows[0]
    head = ["index", *(labels(c) for c in controllers), *(f"{labels(c)} / {labels(baseline)}" for c in compared)]
    head += ["paper's ratio"] if paper else []
    out = ['<table id="table2"><tr>' + "".join(f"<th>{escape(h)}</th>" for h in head) + "</tr>"]
    for row in rows:
        cells = [f"<td>{escape(row['index'])}</td>"]
        cells += [cell(row[c], index=row["index"], controller=c, kind="value") for c in controllers]
        cells += [cell(row["ratios"][c], 3, index=row["index"], controller=c, kind="ratio") for c in compared]
        if paper:
            cells.append(cell(row["paper_ratio"], 3, index=row["index"], kind="paper"))
        out.append(f'<tr data-index="{escape(row["index"])}">' + "".join(cells) + "</tr>")
    return "\n".join(out) + "</table>"


def run_indexes_html(run, labels):
    """A single run's Table 2 column (run.json's indexes)."""
    from ..results.table2 import INDEXES
    ix = run.meta.get("indexes") or {}
    if not ix:
        return '<p class="note">No indexes: the run has no control result.</p>'
    out = [f'<table id="table2"><tr><th>index</th><th>{escape(labels(run.name))}</th></tr>']
    for index in INDEXES:
        out.append(f'<tr data-index="{escape(index.label)}"><td>{escape(index.label)}</td>'
                   f'{cell(index.of(ix), index=index.label, controller=run.name, kind="value")}</tr>')
    return "\n".join(out) + "</table>"


def status_html(runs, labels):
    """Each run's status and settings from its run.json; a divergence or failure with its time and reason."""
    out = ['<table id="runs"><tr><th>run</th><th>status</th><th>until (s)</th><th>why</th><th>Ts (s)</th>'
           '<th>link</th><th>target</th><th>wall time (s)</th></tr>']
    for r in runs:
        m = r.meta
        link = m.get("link") or {}
        target = (m.get("target") or {}).get("target", "host")
        until = m.get("simulated_until", "")
        out.append(f'<tr data-run="{escape(r.name)}"><td>{escape(labels(r.name))}</td>'
                   f'<td class="status-{escape(r.status)}">{escape(r.status)}</td>{cell(until, 6)}'
                   f'<td style="text-align:left">{escape(r.reason)}</td>{cell(m.get("Ts", ""))}'
                   f'<td>{escape(str(link.get("mode", "")))} {escape(plain(link.get("baud", "")))}</td>'
                   f'<td>{escape(str(target))}</td>{cell(m.get("wall_time_s", ""), 3)}</tr>')
    out.append("</table>")
    if runs:
        s = runs[0].meta.get("scenario", {})
        v = runs[0].meta.get("versions", {})
        out.append(f'<p class="note">scenario {escape(str(s.get("name", "")))} ({escape(source_name(s.get("source", "")))}), '
                   f'stop time {number(s.get("stop_time", ""))} s; '
                   + ", ".join(f"{escape(k)} {escape(str(x))}" for k, x in v.items()) + "</p>")
    return "\n".join(out)


def regress_html(regress):
    passed = regress.get("passed")
    signals = regress.get("signals", [])
    out = [f'<p id="regress-verdict" class="status-{"completed" if passed else "failed"}">'
           f'{"PASSED" if passed else "FAILED"}: {sum(1 for s in signals if s.get("passed"))} of {len(signals)} '
           f'signals inside their tube (reference {escape(source_name(regress.get("reference", "")))})</p>',
           "<table><tr><th>signal</th><th>worst / tube</th><th>at t (s)</th><th>run</th><th>reference</th></tr>"]
    for s in signals[:12]:
        out.append(f'<tr><td>{escape(str(s.get("name")))}</td>{cell(s.get("worst", ""), 3)}{cell(s.get("time", ""), 6)}'
                   f'{cell(s.get("got", ""), 7)}{cell(s.get("ref", ""), 7)}</tr>')
    return "\n".join(out) + "</table>"


def summary_html(summary, markdown_text):
    """A campaign's summary: its own markdown tables (summary.md, cosim/campaign/summary.py) as HTML."""
    if summary is None:
        return '<p class="note">No summary.json yet: no run of this campaign has finished.</p>'
    return markdown_tables(markdown_text)


def markdown_tables(text):
    """Markdown as the campaign summary writes it (headings, paragraphs, pipe tables) to HTML."""
    out, table = [], []

    def flush():
        if table:
            rows = [r for r in table if not set(r.replace("|", "").strip()) <= set("-: ")]
            html = ["<table>"]
            for k, r in enumerate(rows):
                tag = "th" if k == 0 else "td"
                html.append("<tr>" + "".join(f"<{tag}>{escape(c.strip())}</{tag}>" for c in r.strip().strip("|").split("|"))
                            + "</tr>")
            out.append("".join(html) + "</table>")
            table.clear()
    for line in text.splitlines():
        if line.lstrip().startswith("|"):
            table.append(line)
            continue
        flush()
        if line.startswith("#"):
            level = min(len(line) - len(line.lstrip("#")) + 1, 4)
            out.append(f"<h{level}>{escape(line.lstrip('#').strip())}</h{level}>")
        elif line.strip():
            out.append(f"<p>{escape(line)}</p>")
    flush()
    return "\n".join(out)


def figures_html(root, files):
    """The folder's PNG figures (those no interactive plot replaces: a campaign's, the maps, the tubes)."""
    pngs = [f for f in files if f.suffix == ".png"]
    return "\n".join(f'<figure><img src="{escape(f.as_posix())}" alt="{escape(f.name)}" style="max-width:100%">'
                     f'<figcaption class="note">{escape(f.as_posix())}</figcaption></figure>' for f in pngs)


def files_html(files):
    return "<ul id=\"raw-files\">" + "".join(f'<li><a href="{escape(f.as_posix())}">{escape(f.as_posix())}</a></li>'
                                             for f in files) + "</ul>"


REPLAY_CONTROLS = """<section id="replay-section"><div id="replay-bar"><button id="replay-play">play</button>
<label>speed <select id="replay-speed"><option>0.25</option><option>0.5</option><option selected>1</option>
<option>2</option><option>4</option><option>8</option></select></label>
<div id="replay-track"><input type="range" id="replay-time" min="0" max="0" value="0" step="1">
<div id="replay-events"></div></div><span id="replay-clock">0.00 s</span></div>
<div id="replay-event-list"></div><div id="replay-views"></div></section>"""


def page(folder, scene, figures, markdown_summary=""):
    """The whole HTML text of a Folder's report; scene: scene.scene()'s dict or None; figures:
    [(id, plotly.js's {data, layout})]."""
    from plotly.offline import get_plotlyjs
    from .style import style

    def labels(name):
        return style(name)["label"]
    title = f"uam-cosim report: {folder.title} ({folder.root.name})"
    body = [f"<h1>{escape(title)}</h1>",
            f'<p class="note">made {datetime.datetime.now().isoformat(timespec="seconds")} from the files of this '
            f"folder, {escape(folder.root.name)} (`uam-cosim report FOLDER` makes it again)</p>"]
    if folder.kind == "campaign":
        body += ["<h2>Summary</h2>", summary_html(folder.summary, markdown_summary)]
        if figures:
            body += ["<h2>The runs</h2>"] + [f'<div id="{i}" class="figure"></div>' for i, _ in figures]
        body += ["<h2>Figures</h2>", figures_html(folder.root, folder.files)]
    else:
        body += ["<h2>Runs</h2>", status_html(folder.runs, labels), "<h2>Table 2</h2>",
                 table2_html(folder.table2, labels) if folder.table2 is not None else
                 run_indexes_html(folder.runs[0], labels) if folder.runs else ""]
        if folder.regress is not None:
            body += ["<h2>Regression</h2>", regress_html(folder.regress)]
        if scene is not None:
            body += ["<h2>3D replay</h2>", '<p class="note">Poses from the time series through the plant\'s own '
                     f'kinematics, {1 / scene["step"]:g} frames per simulated second; drag a view to turn all views.</p>',
                     REPLAY_CONTROLS]
        else:
            body.append('<p class="note">No replay: no run has a time series to draw.</p>')
        if figures:
            body += ["<h2>Time series</h2>"] + [f'<div id="{i}" class="figure"></div>' for i, _ in figures]
        if folder.regress is not None:
            body += [figures_html(folder.root, [f for f in folder.files if f.parts[0] == "figures"])]
    body += ["<h2>Raw files</h2>", files_html(folder.files)]
    payload = plain_json({"scene": scene, "figures": [{"id": i, "figure": f} for i, f in figures]})
    js = resources.files(__package__)
    return "\n".join([
        "<!DOCTYPE html>", '<html lang="en"><head><meta charset="utf-8">',
        f'<meta name="generator" content="{GENERATOR}">', f"<title>{escape(title)}</title>",
        f"<style>{STYLE}</style>", f"<script>{script(get_plotlyjs())}</script>", "</head><body>",
        *body, f'<script type="application/json" id="report-data">{script(payload)}</script>',
        f"<script>{script(js.joinpath('plots.js').read_text())}</script>",
        f"<script>{script(js.joinpath('replay.js').read_text())}</script>",
        "</body></html>"])
