"""A campaign from its file to its folder: every sample checked before anything is written, the
runs still missing flown, each kept as it finishes (docs/campaigns.md)."""
from pathlib import Path

from ..results import OutputError
from . import sampling
from .engine import CampaignProgress, run_tasks
from .store import RunStore, fingerprint, read_manifest, schema, write_manifest


def fmu_digests(fmus):
    """{name: the digest of the inputs each FMU was built from} (it names the FMUs' content)."""
    from ..fmubuild.builder import recorded_digest
    return {name: recorded_digest(path) for name, path in sorted(fmus.items())}


def tasks_left(samples, controllers, done):
    """(Sample, controller) not in `done`, the controllers of one sample together (so paired
    comparisons fill in as the campaign goes)."""
    return [(s, c) for s in samples for c in controllers if (s.index, c) not in done]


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
                 scheduler=None, keep_series=False, show_progress=True):
    """Fly what is missing of `campaign` into `folder` (new, or with resume its own earlier
    folder). Returns (Outcome, RunStore)."""
    folder = Path(folder)
    samples = samples if samples is not None else sampling.samples(campaign)
    digests = fmu_digests({n: fmus[n] for n in ("plant", *campaign.controllers)})
    if resume:
        keep_series = check_resume(folder, campaign, digests)["keep_series"]
    else:
        write_manifest(folder, campaign, digests, keep_series)
    store = RunStore(folder, schema(campaign))
    tasks = tasks_left(samples, campaign.controllers, store.done)
    progress = CampaignProgress(campaign.name, len(tasks), enabled=show_progress)
    outcome = run_tasks(tasks, store, fmus, engine=engine, workers=workers, client=client, scheduler=scheduler,
                        keep_series=keep_series, progress=progress)
    return outcome, store
