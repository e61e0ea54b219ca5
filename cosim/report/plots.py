"""The paper's Fig. 2 (attitude, tracking errors, arm) and Fig. 3 (inputs) as interactive plotly.js
figures: every run overlaid, all time axes linked, the mission's events as dotted lines. Each
trace is thinned to at most MAX_POINTS samples (the page stays small; the CSV keeps them all)."""
import numpy as np

from ..columns import APPLIED, REF, STATE
from ..results.indexes import tracking_errors
from .style import style

MAX_POINTS = 2500

FIG2 = [("roll phi (rad)", "q", 0), ("pitch theta (rad)", "q", 1), ("yaw error (rad)", "e", 0),
        ("x error (m)", "e", 1), ("y error (m)", "e", 2), ("z error (m)", "e", 3),
        ("b1 (rad)", "q", 6), ("b2 (rad)", "q", 7), ("b3 (rad)", "q", 8)]
FIG3 = [(f"f{k} (N)", "u", k - 1) for k in range(1, 5)] + [(f"tau{k} (N m)", "u", k + 3) for k in range(1, 4)]


def thinned(n, most=MAX_POINTS):
    """The samples kept of n: every k-th, and the last (where a divergence ends the run)."""
    k = max(1, int(np.ceil(n / most)))
    idx = np.arange(0, n, k)
    return idx if idx[-1] == n - 1 else np.append(idx, n - 1)


def series(values):
    """An array as plotly.js reads a typed array: {dtype, bdata} (float32, base64)."""
    from .scene import packed
    return {"dtype": "f4", "bdata": packed(values)}


def trace(t, y, name, group, legend, axis, line, step=False):
    """One panel's line as plotly.js takes it: a plain dict (plotly.py's validation of each of
    the ~50 traces took much of the report's time)."""
    return {"type": "scatter", "mode": "lines", "x": series(t), "y": series(y), "name": name, "legendgroup": group,
            "showlegend": legend, "xaxis": f"x{axis}", "yaxis": f"y{axis}", "line": {**line, **({"shape": "hv"} if step else {})}}


# plotly draws its tool bar in the top right corner, about 30 px high: the title and the legend
# go below that strip, the panels' titles below them (TOP px of margin in all).
TOOL_BAR, TOP = 36, 120


def below_tool_bar():
    """A title's placement below the tool bar's strip, at the left."""
    return {"yref": "container", "y": 1, "yanchor": "top", "pad": {"t": TOOL_BAR}, "x": 0.01, "xanchor": "left"}


def grid_layout(panels, columns, title, event_times, gap=(0.06, 0.08)):
    """plotly.js's layout of a grid of panels (what plotly's make_subplots computes, written out:
    its validation took a second a figure): every time axis matches the first, each panel's
    title above it, the events as dotted lines on every panel."""
    rows = int(np.ceil(len(panels) / columns))
    width, height = (1 - gap[0] * (columns - 1)) / columns, (1 - gap[1] * (rows - 1)) / rows
    axis = lambda k: "" if k == 0 else str(k + 1)    # noqa: E731 (plotly's names: x, x2, x3, ...)
    tall = 260 * rows + TOP - 70         # the panels as tall as they were with 90 px of margin
    layout = {"title": {"text": title, **below_tool_bar()}, "height": tall,
              "margin": {"l": 50, "r": 20, "t": TOP, "b": 40},
              "hovermode": "x unified", "plot_bgcolor": "white", "showlegend": True,
              "legend": {"orientation": "h", "yref": "container", "y": 1 - TOOL_BAR / tall, "yanchor": "top",
                         "x": 1, "xanchor": "right"},
              "annotations": [], "shapes": []}
    for k, (label, _, _) in enumerate(panels):
        r, c = divmod(k, columns)
        x0, y1 = c * (width + gap[0]), 1 - r * (height + gap[1])
        a = axis(k)
        layout[f"xaxis{a}"] = {"domain": [x0, x0 + width], "anchor": f"y{a}", "gridcolor": "#e5e5e5",
                               "showspikes": True, "spikemode": "across", "spikethickness": 1,
                               **({"matches": "x"} if k else {}),
                               **({"title": {"text": "time (s)"}} if k + columns >= len(panels) else
                                  {"showticklabels": False})}
        layout[f"yaxis{a}"] = {"domain": [y1 - height, y1], "anchor": f"x{a}", "gridcolor": "#e5e5e5",
                               "zerolinecolor": "#bbbbbb"}
        layout["annotations"].append({"text": label, "x": x0 + width / 2, "y": y1, "xref": "paper", "yref": "paper",
                                      "xanchor": "center", "yanchor": "bottom", "showarrow": False,
                                      "font": {"size": 13}})
        layout["shapes"] += [{"type": "line", "x0": t, "x1": t, "xref": f"x{a}", "y0": 0, "y1": 1,
                              "yref": f"y{a} domain", "line": {"color": "grey", "width": 1, "dash": "dot"}}
                             for t in event_times]
    return layout, [axis(k) for k in range(len(panels))]


def figure(runs, panels, columns, title, event_times, arm_reference=False):
    """The figure as plotly.js's {data, layout}, every run overlaid."""
    layout, axis = grid_layout(panels, columns, title, event_times)
    data = []
    for r in runs:
        d = r.data[thinned(len(r.data))]
        signals = {"q": d[:, STATE][:, :9], "e": tracking_errors(d), "u": d[:, APPLIED]}
        st = style(r.name)
        for k, (label, block, col) in enumerate(panels):
            data.append(trace(d[:, 0], signals[block][:, col], st["label"], r.name, k == 0, axis[k],
                              {"color": st["color"], "width": 1}, step=block == "u"))
    if arm_reference and runs:
        d = runs[0].data[thinned(len(runs[0].data))]
        for k, (label, block, col) in enumerate(panels):
            if block == "q" and col >= 6:
                data.append(trace(d[:, 0], d[:, REF][:, col - 2], "reference", "reference", col == 6, axis[k],
                                  {"color": "black", "width": 1, "dash": "dash"}))
    return {"data": data, "layout": layout}


def time_series_figures(folder, event_times):
    """[(id, {data, layout})] of the folder's drawable runs: Fig. 2 and Fig. 3."""
    runs = [r for r in folder.runs if r.data is not None]
    if not runs:
        return []
    return [("fig2", figure(runs, FIG2, 3, "Fig. 2: attitude, tracking errors and arm angles", event_times, True)),
            ("fig3", figure(runs, FIG3, 4, "Fig. 3: control inputs (as applied)", event_times))]


def campaign_figure(rows):
    """A campaign's indexes, one panel per Table 2 row: each completed run a point per
    controller (hover: its sample), over a box of their spread, on a log scale. None without
    a completed run."""
    from ..results.table2 import INDEXES
    done = [r for r in rows if r.get("completed")]
    if not done:
        return None
    controllers = list(dict.fromkeys(str(r["controller"]) for r in done))
    layout, axis = grid_layout([(i.label, "", 0) for i in INDEXES], 4, "Each run's indexes, per controller "
                               "(completed runs; a diverged run's indexes cover only the time before it)", [])
    layout["hovermode"] = "closest"      # a run's point, not every box at that category
    for k, index in enumerate(INDEXES):
        a = axis[k]
        layout[f"yaxis{a}"]["type"] = "log"
        x = layout[f"xaxis{a}"]
        for key in ("matches", "title", "showticklabels", "showspikes", "spikemode", "spikethickness"):
            x.pop(key, None)      # a category per controller, each panel its own
    data = []
    for c in controllers:
        st = style(c)
        mine = [r for r in done if str(r["controller"]) == c]
        for k, index in enumerate(INDEXES):
            data.append({"type": "box", "y": [r[index.column] for r in mine], "name": st["label"],
                         "legendgroup": c, "showlegend": k == 0, "boxpoints": "all", "jitter": 0.4,
                         "text": [f"sample {r['sample']}" for r in mine], "marker": {"color": st["color"], "size": 4},
                         "line": {"color": st["color"]}, "xaxis": f"x{axis[k]}", "yaxis": f"y{axis[k]}"})
    return {"data": data, "layout": layout}
