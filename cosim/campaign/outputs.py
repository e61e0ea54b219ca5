"""What a campaign folder holds beside its runs: summary.json and .md, figures/ and maps/,
made from every row in the folder (docs/campaigns.md)."""
from ..results import folders as results   # by module: what a test puts in its place is used
from .parts import sources
from .store import MANIFEST


def campaign_outputs(folder, campaign, runs, map_axes, figures=True):
    """summary.json and .md, the figures and the maps, from runs (runs.parquet's table, or its
    rows as dicts). Returns (summary, problems): what could not be written is a problem, the
    runs are kept."""
    from . import levels
    from .figures import save_campaign_figures
    from .divergence_fit import as_json, divergence_thresholds
    from .summary import markdown, sensitivity, summarize
    problems = []
    summary = summarize(runs, campaign.controllers, seed=campaign.seed, baseline=campaign.baseline)
    sens = sensitivity(runs, campaign, campaign.baseline)
    # the figures, the maps, the levels and the divergence fits go run by run: they take rows
    rows = runs.to_pylist() if hasattr(runs, "to_pylist") else runs
    if sens is not None:
        summary["sensitivity"] = sens
    by_level = levels.paired_by_level(rows, campaign, campaign.baseline)
    if by_level is not None:
        summary["by_level"] = by_level
    thresholds = divergence_thresholds(rows, campaign)
    if thresholds:
        summary["divergence"] = as_json(thresholds)
    if figures:
        try:
            save_campaign_figures(folder, rows, campaign)
            levels.save_figures(by_level, folder / "figures")
        except Exception as e:
            problems.append(results.write_problem(str(folder / "figures"), e))
    summary["stability_maps"] = campaign_maps(folder, campaign, map_axes, rows, problems)
    try:
        results.write_json(folder / "summary.json", summary)
        (folder / "summary.md").write_text(markdown(summary, campaign.name) + levels.markdown(by_level))
    except OSError as e:
        problems.append(results.write_problem(str(folder / "summary"), e))
    return summary, problems


def campaign_maps(folder, campaign, map_axes, rows, problems):
    """Each [[map]] of the campaign with its flown runs drawn on it, and how far they agree."""
    from ..laws.registry import NAMES
    from . import stability_map
    out = []
    for k, (x_axis, y_axis) in enumerate(map_axes):
        # a user's FMU has no symbolic law to linearize: the maps cover the registered laws
        laws = [c for c in campaign.controllers if c in NAMES and not hasattr(c, "path")]
        if not laws:
            continue
        m = stability_map.stability_map(campaign.base, x_axis, y_axis, laws)
        flown = stability_map.flown_points(rows, x_axis, y_axis)
        try:
            stability_map.save(m, folder / "maps", f"map{k}", flown)
        except OSError as e:
            problems.append(results.write_problem(str(folder / "maps"), e))
        out.append({"x": x_axis.target, "y": y_axis.target,
                    "flown_vs_linear": stability_map.agreement(m, flown, campaign.stop_time,
                                                               campaign.base["controller"]["Ts"])})
    return out


def forget_unflown(folder, resume):
    """A new campaign folder in which no run finished: remove the campaign.json it was started
    with, so the folder goes too. True if it did."""
    if resume or sources(folder):
        return False
    (folder / MANIFEST).unlink(missing_ok=True)
    return True
