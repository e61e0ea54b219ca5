"""A campaign from its file to its folder: the runs still missing flown, their samples made as
they go, each run kept as it finishes (docs/campaigns.md)."""
from pathlib import Path

from ..results.folders import OutputError, check_free_space, check_writable
from . import parts
from .definition import CampaignError
from .engine import CampaignProgress, run_tasks
from .store import (MANIFEST, RunStore, fingerprint, mark_keep_series, output_bytes, read_manifest, schema,
                    write_manifest)


def fmu_digests(fmus):
    """{name: the digest of the inputs each FMU was built from} (it names the FMUs' content); a
    user's FMU, not built here, by the digest of its file."""
    import hashlib
    from ..fmubuild.builder import recorded_digest
    return {str(name): recorded_digest(path) or hashlib.sha256(Path(path).read_bytes()).hexdigest()
            for name, path in sorted(fmus.items())}


def fmu_guids(fmus):
    """{name: the GUID of each FMU}, as a run's run.json names the FMUs it flew."""
    from fmpy import read_model_description
    return {str(name): read_model_description(str(path)).guid for name, path in sorted(fmus.items())}


def tasks_left(samples, controllers, done, runs=0):
    """Yield the runs not in `done`, the controllers of one sample together (so paired
    comparisons fill in as the campaign goes): (Sample, controller) of the given samples, or
    without them (None) (sample index, controller) of the campaign's `runs` samples, which the
    workers make."""
    if samples is None:
        return ((i, c) for i in range(runs) for c in controllers if (i, c) not in done)
    return ((s, c) for s in samples for c in controllers if (s.index, c) not in done)


def runs_left(samples, campaign, done):
    """How many runs tasks_left yields, without making the samples."""
    if samples is None:
        return campaign.runs * len(campaign.controllers) - len(done)
    return sum((s.index, c) not in done for s in samples for c in campaign.controllers)


def check_resume(folder, campaign, digests):
    """The manifest of a folder to resume; OutputError unless it is this very campaign."""
    manifest = read_manifest(folder)
    if manifest.get("fingerprint") != fingerprint(campaign, digests):
        why = "the campaign file differs" if manifest.get("campaign") != campaign.table else \
            "the base scenario or the FMUs differ (rebuilt from changed sources?)"
        raise OutputError(f"--resume {folder}: it holds another campaign than {campaign.source} ({why}); "
                          "its runs would not be comparable, nothing was flown")
    return manifest


def run_campaign(campaign, folder, fmus, samples=None, resume=False, engine="dask", workers=None, client=None,
                 scheduler=None, keep_series=False, show_progress=True, log=lambda message: None):
    """Fly what is missing of `campaign` into `folder` (new, or with resume its own earlier
    folder): its samples, or without them (None) every sample, made as it flies. A resume keeps the series if the folder was started with them, or keep_series asks
    for them from now on. log: where notes go. Returns (CampaignOutcome, RunStore)."""
    folder = Path(folder)
    flown = {n: fmus[n] for n in campaign.fmu_names()}
    digests = fmu_digests(flown)
    if resume:
        manifest = check_resume(folder, campaign, digests)
        try:
            check_writable(folder)
        except OSError as e:
            raise OutputError(f"--resume {folder}: cannot write there ({e.strerror or e}); nothing was flown") from None
    else:
        write_manifest(folder, campaign, digests, keep_series, fmu_guids(flown))
    store = RunStore(folder, schema(campaign))
    if resume and not manifest["keep_series"]:
        if keep_series:     # asked for now: the folder keeps series from here on
            mark_keep_series(folder, manifest)
            log(f"--keep-series: series/ holds the runs flown from now on; the {len(store.done)} runs "
                "flown before have none")
    elif resume:
        keep_series = True  # a folder started with --keep-series keeps them for every run
    total = runs_left(samples, campaign, store.done)
    check_free_space(folder, output_bytes(campaign, total, keep_series),
                     f"campaign {campaign.name}: {total} runs" + (" with their series" if keep_series else ""))
    progress = CampaignProgress(campaign.name, total, enabled=show_progress)
    tasks = tasks_left(samples, campaign.controllers, store.done, campaign.runs)
    try:
        outcome = run_tasks(tasks, store, fmus, engine=engine, workers=workers, client=client, scheduler=scheduler,
                            keep_series=keep_series, progress=progress, campaign=campaign)
    except BaseException as e:
        try:
            store.compact()
        except OSError:     # the parts keep the runs, and a resume reads them
            pass
        if isinstance(e, CampaignError):   # a sample made as it flew, beyond those checked ahead
            kept = f"the {len(store.done)} runs finished are kept in {folder}" if len(store.done) else \
                "no run had finished"
            raise CampaignError(f"{e}; the campaign stopped there, {kept}") from None
        raise
    store.compact()
    return outcome, store


def saved_campaign(folder):
    """(Campaign, rows) of a campaign folder, from its campaign.json and runs.parquet (no rows
    if none finished); OutputError naming what is damaged."""
    from .definition import parse
    manifest = read_manifest(folder, what="plot:")
    try:
        campaign = parse(manifest["campaign"], manifest.get("source", str(folder)), base=manifest["base_scenario"])
    except (KeyError, TypeError, ValueError) as e:     # ValueError: a CampaignError or ScenarioError
        raise OutputError(f"plot: {Path(folder) / MANIFEST}: its campaign is not valid ({type(e).__name__}: {e})") \
            from None
    return campaign, parts.all_runs(folder, schema(campaign)).to_pylist()
