"""campaign(): a campaign file flown into its folder, and its summary (docs/api.md)."""
from dataclasses import dataclass, field
from pathlib import Path

from .errors import UsageError
from .request import FlightRequest, built_fmus


@dataclass
class CampaignResult:
    """A campaign's folder and what became of it."""
    folder: Path = None      # None when a write fault left no run, so no folder
    summary: dict = None     # summary.json's content; None when a write fault stopped the campaign
    outcome: object = None   # the engine's CampaignOutcome: .failed lists (sample, controller, message) of failed runs
    problems: list = field(default_factory=list)   # what could not be written, one line each
    campaign: object = None  # the Campaign flown
    text: str = ""           # summary.md


def campaign(name_or_path, out="results", request=None, *, resume=None, engine="dask", workers=None, scheduler=None,
             keep_series=False, **options):
    """Fly a campaign (a built-in name or a TOML path) into OUT/<name>-campaign-<time>/, or
    with resume=FOLDER only the runs missing from that earlier folder of the same campaign:
    runs.parquet, summary.md/json, figures/, maps/ and report.html (unless report is False).
    engine: 'dask' (a LocalCluster of `workers`, or the scheduler at `scheduler`) or 'local' (a
    process pool). keep_series also
    keeps every run's time series. A divergence is a result; a failed run is in outcome.failed.
    The options of a flight that apply to many runs (a FlightRequest, or as keywords): figures,
    report, progress, log(line) for the notes (default: stderr); the file sets the rest. Bad
    input raises before anything is written."""
    from contextlib import nullcontext
    from ..extras import require
    require("campaign", "a campaign")    # runs.parquet and the engine: before anything is read or written
    from ..results import folders as results
    from ..campaign import definition, engine as engines, sampling, stability_map
    from ..campaign.outputs import campaign_outputs, forget_unflown
    from ..campaign.runner import run_campaign
    from ..campaign.summary import markdown
    request = FlightRequest.of("campaign", request, **options)
    request.refuse_for_many_runs("campaign")
    figures, report, progress, log = request.figures, request.report, request.progress, request.log
    if engine not in ("dask", "local"):
        raise UsageError(f"campaign: engine {engine!r}: expected dask or local")
    if scheduler and engine == "local":
        raise UsageError("campaign: --scheduler names a Dask cluster; it cannot go with --engine local")
    c = definition.load(str(name_or_path) if isinstance(name_or_path, Path) else name_or_path)
    sampling.check_ahead(c, CHECKED_AHEAD)   # before anything is written; the rest as they fly
    map_axes = stability_map.campaign_axes(c)
    if engine == "dask":               # a cluster that is not there: before any folder is made
        address, named_by = engines.scheduler_address(scheduler)
        if address:
            engines.check_scheduler(address, named_by)
    if resume:
        where = Path(resume)
        if not where.is_dir():
            raise UsageError(f"campaign: --resume {where} is not a folder")
        where = nullcontext(where)
    else:
        where = results.results_folder(out, f"{c.name}-campaign")
    with where as folder:
        fmus = {**built_fmus(progress, log, c.solves), **external_fmus(c.controllers)}
        try:
            outcome, store = run_campaign(c, folder, fmus, resume=bool(resume), engine=engine,
                                          workers=workers, scheduler=scheduler, keep_series=keep_series,
                                          show_progress=progress, log=lambda m: log(f"note: {m}"))
        except OSError as e:   # runs.parquet, or its parts, keep every run finished before the fault
            problem = results.write_problem(str(folder), e)
            if forget_unflown(folder, resume):
                return CampaignResult(problems=[f"{problem}; no run was kept, nor the folder"], campaign=c)
            return CampaignResult(folder=folder, campaign=c, problems=[
                f"{problem}; the runs finished before are kept in {folder}, `--resume {folder}` flies the rest"])
        except BaseException:
            forget_unflown(folder, resume)
            raise
        summary, problems = campaign_outputs(folder, c, store.table(), map_axes, figures)
        if report:
            from .flight import write_report
            problems += write_report(folder, None)
    return CampaignResult(folder, summary, outcome, problems, c, markdown(summary, c.name))


# The samples checked before the folder is made (about 0.5 ms each): a campaign of up to this
# many finds a bad combination of values as bad input with nothing written, a larger one starts
# within a second and checks the rest as they fly.
CHECKED_AHEAD = 500


def external_fmus(controllers):
    """{name: path} of the users' controller FMUs among the controllers."""
    return {c: c.path for c in controllers if hasattr(c, "path")}
