"""The paper's Fig. 2 (attitude, tracking errors, arm) and Fig. 3 (inputs) as interactive plotly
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


def figure(runs, panels, columns, title, event_times, arm_reference=False):
    from plotly.subplots import make_subplots
    import plotly.graph_objects as go
    rows = int(np.ceil(len(panels) / columns))
    fig = make_subplots(rows=rows, cols=columns, shared_xaxes="all", subplot_titles=[p[0] for p in panels],
                        vertical_spacing=0.08, horizontal_spacing=0.06)
    for n, r in enumerate(runs):
        idx = thinned(len(r.data))
        d = r.data[idx]
        t = d[:, 0].astype("f4")
        signals = {"q": d[:, STATE][:, :9], "e": tracking_errors(d), "u": d[:, APPLIED]}
        st = style(r.name)
        for k, (label, block, col) in enumerate(panels):
            fig.add_trace(go.Scatter(x=t, y=signals[block][:, col].astype("f4"), mode="lines", name=st["label"],
                                       legendgroup=r.name, showlegend=k == 0, line=dict(color=st["color"], width=1),
                                       line_shape="hv" if block == "u" else "linear"),
                          row=k // columns + 1, col=k % columns + 1)
    if arm_reference and runs:
        d = runs[0].data[thinned(len(runs[0].data))]
        for k, (label, block, col) in enumerate(panels):
            if block == "q" and col >= 6:
                fig.add_trace(go.Scatter(x=d[:, 0].astype("f4"), y=d[:, REF][:, col - 2].astype("f4"), mode="lines",
                                           name="reference", legendgroup="reference", showlegend=col == 6,
                                           line=dict(color="black", width=1, dash="dash")),
                              row=k // columns + 1, col=k % columns + 1)
    # the events as one list of shapes (plotly's add_vline validates each shape on every subplot, slowly)
    axes = [""] + [str(k) for k in range(2, rows * columns + 1)]
    fig.update_layout(shapes=[dict(type="line", x0=t, x1=t, xref=f"x{a}", y0=0, y1=1, yref=f"y{a} domain",
                                   line=dict(color="grey", width=1, dash="dot"))
                              for t in event_times for a in axes[:len(panels)]])
    fig.update_xaxes(showspikes=True, spikemode="across", spikethickness=1)
    for c in range(1, columns + 1):
        fig.update_xaxes(title_text="time (s)", row=rows, col=c)
    fig.update_layout(title=title, height=260 * rows, margin=dict(l=50, r=20, t=70, b=40), hovermode="x unified",
                      template="plotly_white", legend=dict(orientation="h", y=1.06, x=1, xanchor="right"))
    return fig


def time_series_figures(folder, event_times):
    """[(id, plotly Figure)] of the folder's drawable runs: Fig. 2 and Fig. 3."""
    runs = [r for r in folder.runs if r.data is not None]
    if not runs:
        return []
    return [("fig2", figure(runs, FIG2, 3, "Fig. 2: attitude, tracking errors and arm angles", event_times, True)),
            ("fig3", figure(runs, FIG3, 4, "Fig. 3: control inputs (as applied)", event_times))]
