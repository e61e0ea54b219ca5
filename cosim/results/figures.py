"""The paper's figures from results: Fig. 2 (attitude, tracking errors, arm), Fig. 3 (control
inputs), Fig. 4 (3D paths of the UAV and the end effector). Several runs overlay."""
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .indexes import tracking_errors  # noqa: E402
from ..columns import APPLIED, EE, QC_NAMES, REF, STATE  # noqa: E402
from ..laws.registry import LAWS  # noqa: E402

STYLES = {law.name: dict(color=law.colour, label=law.label) for law in LAWS}


def _style(name):
    """A registered law's colour and label; another controller (an FMU) its name, and the
    next colour matplotlib picks."""
    return STYLES.get(name, dict(label=name))


def figure2(runs):
    """Roll and pitch; position and yaw errors; arm angles with their reference."""
    fig, axes = plt.subplots(3, 3, figsize=(13, 8.5), sharex=True)
    for name, data in runs:
        t, q, e, st = data[:, 0], data[:, STATE][:, :9], tracking_errors(data), _style(name)
        for k, (ax, label) in enumerate(zip(axes[0, :2], ["roll phi (rad)", "pitch theta (rad)"])):
            ax.plot(t, q[:, k], lw=0.8, **st)
            ax.set_ylabel(label)
        axes[0, 2].plot(t, e[:, 0], lw=0.8, **st)
        axes[0, 2].set_ylabel("yaw error (rad)")
        for k in range(3):
            axes[1, k].plot(t, e[:, 1 + k], lw=0.8, **st)
            axes[1, k].set_ylabel(f"{QC_NAMES[1 + k]} error (m)")
            axes[2, k].plot(t, q[:, 6 + k], lw=0.8, **st)
            axes[2, k].set_ylabel(f"b{k + 1} (rad)")
    for k in range(3):
        axes[2, k].plot(runs[0][1][:, 0], runs[0][1][:, REF][:, 4 + k], "k--", lw=0.8, label="reference")
        axes[2, k].set_xlabel("time (s)")
    for ax in axes.flat:
        ax.grid(alpha=0.3)
    axes[0, 0].legend(loc="best", fontsize=8)
    axes[2, 0].legend(loc="best", fontsize=8)
    fig.suptitle("Fig. 2: attitude, tracking errors and arm angles")
    fig.tight_layout()
    return fig


def figure3(runs):
    """The control inputs as applied to the plant."""
    fig, axes = plt.subplots(2, 4, figsize=(14, 6), sharex=True)
    labels = [f"f{k} (N)" for k in range(1, 5)] + [f"tau{k} (N m)" for k in range(1, 4)]
    for name, data in runs:
        for k in range(7):
            ax = axes.flat[k]
            ax.step(data[:, 0], data[:, APPLIED][:, k], where="post", lw=0.7, **_style(name))
            ax.set_ylabel(labels[k])
    axes.flat[7].axis("off")
    for ax in axes[1]:
        ax.set_xlabel("time (s)")
    for ax in axes.flat[:7]:
        ax.grid(alpha=0.3)
    axes.flat[0].legend(fontsize=8)
    fig.suptitle("Fig. 3: control inputs")
    fig.tight_layout()
    return fig


def _box_edges(ax, low, high):
    import itertools
    corners = np.array(list(itertools.product(*zip(low, high))))
    for a, b in itertools.combinations(range(8), 2):
        if np.count_nonzero(corners[a] != corners[b]) == 1:
            ax.plot(*zip(corners[a], corners[b]), color="0.4", lw=0.8)


def figure4(runs, waypoints=(), obstacles=()):
    """3D path of the UAV and of the end effector, with the reference, the planned waypoints
    and the obstacles (as the planner saw them, without clearance)."""
    fig = plt.figure(figsize=(8, 7))
    ax = fig.add_subplot(projection="3d")
    for low, high in obstacles:
        _box_edges(ax, low, high)
    ref = runs[0][1][:, REF][:, 1:4]
    ax.plot(ref[:, 0], ref[:, 1], ref[:, 2], "k--", lw=0.8, label="reference")
    for w in waypoints:
        w = np.asarray(w)
        ax.scatter(w[:, 0], w[:, 1], w[:, 2], color="k", s=10)
    for name, data in runs:
        st = _style(name)
        p, ee = data[:, STATE][:, 3:6], data[:, EE]
        ax.plot(p[:, 0], p[:, 1], p[:, 2], lw=1.0, color=st.get("color"), label=f"UAV, {st['label']}")
        ax.plot(ee[:, 0], ee[:, 1], ee[:, 2], lw=0.6, ls=":", color=st.get("color"),
                label=f"end effector, {st['label']}")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    ax.legend(fontsize=8)
    ax.set_title("Fig. 4: 3D paths")
    fig.tight_layout()
    return fig


def table2_figure(table):
    """Table 2 as bars: each controller's index over the baseline's, per index, and the paper's
    H-inf / W-inf where the table has that pair (a cosim.results.table2.Table2)."""
    from .table2 import INDEXES
    fig, ax = plt.subplots(figsize=(9, 4))
    bars = [(table.labels[c], [table.ratio(i.label, c) for i in INDEXES], _style(c).get("color"))
            for c in table.compared()]
    if table.paper_column():
        bars.append(("paper: H-infinity / W-infinity", [i.paper_ratio for i in INDEXES], "0.6"))
    x, width = np.arange(len(INDEXES)), 0.8 / max(1, len(bars))
    for k, (label, values, color) in enumerate(bars):
        ax.bar(x + (k - (len(bars) - 1) / 2) * width, values, width, label=label, color=color)
    ax.axhline(1.0, color="k", lw=0.8)
    ax.set_yscale("log")
    ax.set_xticks(x, [i.label for i in INDEXES], rotation=30)
    base = table.labels[table.baseline]
    ax.set_ylabel(f"index / {base}'s")
    ax.legend(fontsize=8)
    ax.set_title(f"Table 2: ratio of the indexes to {base}'s (above 1: {base} better)")
    fig.tight_layout()
    return fig


def save_figures(folder, runs, waypoints=(), table=None, obstacles=()):
    folder.mkdir(parents=True, exist_ok=True)
    written = []
    figs = [("fig2_attitude_errors_arm.png", figure2(runs)), ("fig3_inputs.png", figure3(runs)),
            ("fig4_paths_3d.png", figure4(runs, waypoints, obstacles))]
    if table is not None and table.compared():
        figs.append(("table2_ratios.png", table2_figure(table)))
    for name, fig in figs:
        fig.savefig(folder / name, dpi=110)
        plt.close(fig)
        written.append(folder / name)
    return written
