"""calibrate(): fit quantities the paper does not print to its Table 2 ratios (docs/campaigns.md#calibration)."""
from dataclasses import dataclass, field
from pathlib import Path

from .errors import UsageError, keeping
from .request import FlightRequest, built_fmus

BUILT_IN = Path(__file__).resolve().parents[1] / "calibrations"


@dataclass
class Calibration:
    folder: Path = None
    text: str = ""                       # fit.md
    fit: object = None
    problems: list = field(default_factory=list)


def calibrate(name_or_path, out="results", request=None, *, engine="dask", workers=None, **options):
    """Fit a calibration file's factors (a built-in name or a TOML path) into
    OUT/<name>-calibrate-<time>/: fit.json, fit.md, evaluations.csv, figures/. The options of
    a flight that apply to many runs, as campaign()'s (a calibration writes no report.html).
    Bad input raises before anything is written."""
    from ..calibration import fit_file, report
    from ..calibration.evaluator import Evaluator
    from ..calibration.fit import run_fit
    from ..results import folders as results
    from ..scenario import find_file
    from ..campaign.definition import CampaignError
    request = FlightRequest.of("calibrate", request, **options)
    request.refuse_for_many_runs("calibrate")
    figures, progress, log = request.figures, request.progress, request.log
    if engine not in ("dask", "local"):
        raise UsageError(f"calibrate: engine {engine!r}: expected dask or local")
    plan = fit_file.load(find_file(str(name_or_path), BUILT_IN, "calibration", CampaignError))
    name = plan.campaign.name
    folder = None
    try:
        with results.results_folder(out, f"{name}-calibrate") as folder:
            fmus = built_fmus(progress, log, plan.campaign.solves)
            with Evaluator(plan, fmus, engine=engine, workers=workers) as evaluator:
                fit = run_fit(plan, evaluator, progress=log if progress else (lambda line: None))
            report.write_report(folder, plan, fit, name)
            problems = []
            if figures:
                try:
                    report.save_figures(folder / "figures", plan, fit)
                except Exception as e:
                    problems.append(results.write_problem(str(folder / "figures"), e))
    except KeyboardInterrupt as e:     # the fit's runs are in memory until it ends: say what is on disk
        raise keeping(e, f"{folder} holds the files written before it" if folder is not None and folder.exists()
                      else "nothing was kept (a calibration writes its folder when its fit has ended)")
    return Calibration(folder, report.markdown(plan, fit, name), fit, problems)
