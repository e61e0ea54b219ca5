"""A calibration file: a campaign file whose factors are the quantities fitted (each uniform or
loguniform between low and high, the bounds of the search) and a [fit] table: the Table 2 rows
to fit, the seeds the objective is averaged over, and the optimizer's budget."""
import copy
from dataclasses import dataclass, field
import math

from ..campaign import definition
from ..campaign.definition import CampaignError
from ..laws.registry import PAPER_RATIO
from ..results.table2 import INDEXES
from ..scenario import read_toml

ROWS = [i.column for i in INDEXES]                 # ISE_psi .. ISE_b3, IADU
PAPER = {i.column: i.paper_ratio for i in INDEXES}


@dataclass
class FitPlan:
    campaign: object                  # the campaign the factors come from (design and runs unused)
    rows: list                        # the Table 2 columns fitted
    seeds: list                       # the link's and sensors' seeds the objective is averaged over
    generations: int = 8              # differential evolution's iterations
    population: int = 4               # its population per parameter
    seed: int = 0                     # the optimizer's
    profile_points: int = 7           # per parameter, over its bounds
    source: str = ""
    pair: tuple = field(default=PAPER_RATIO)   # the ratio fitted: the paper's

    @property
    def factors(self):
        return self.campaign.factors


def load(path):
    table = read_toml(path, "calibration", CampaignError)
    return parse(table, str(path), base_dir=path.parent)


def parse(table, source="<calibration>", base_dir="."):
    table = copy.deepcopy(table)
    fit = table.pop("fit", {})
    r = definition._CampaignReader(fit, "fit", source, "calibration")
    r.unknown({"rows", "seeds", "generations", "population", "seed", "profile_points"})
    if "design" in table or "runs" in table:
        raise CampaignError(f"calibration {source}: design, runs: a calibration chooses its own samples; give neither")
    if "controllers" in table or "baseline" in table:
        raise CampaignError(f"calibration {source}: controllers, baseline: a calibration fits the paper's ratio "
                            f"{PAPER_RATIO[0]}/{PAPER_RATIO[1]}; give neither")
    campaign = definition.parse({**table, "design": "random", "runs": 1, "controllers": list(PAPER_RATIO)}, source,
                                base_dir=base_dir, kind="calibration")
    if not campaign.factors:
        raise CampaignError(f"calibration {source}: factor: give at least one quantity to fit")
    for i, f in enumerate(campaign.factors):
        if f.distribution not in ("uniform", "loguniform") or not (math.isfinite(f.low) and math.isfinite(f.high)):
            raise CampaignError(f"calibration {source}: factor[{i}]: a fitted quantity is uniform or loguniform "
                                "between low and high (the bounds of the search)")
    names = {c.removeprefix("ISE_"): c for c in ROWS}
    rows = fit.get("rows", list(names))
    if not isinstance(rows, list) or not rows or any(x not in names for x in rows):
        r.fail("fit.rows", f"expected a list of Table 2 rows ({', '.join(names)}), got {rows!r}")
    seeds = fit.get("seeds", [0])
    if not isinstance(seeds, list) or not seeds or any(isinstance(s, bool) or not isinstance(s, int) or s < 0
                                                       for s in seeds):
        r.fail("fit.seeds", f"expected a list of seeds (integers >= 0), got {seeds!r}")
    return FitPlan(campaign=campaign, rows=[names[x] for x in rows], seeds=seeds,
                   generations=r.get("generations", "int", 8, positive=True, maximum=200),
                   population=r.get("population", "int", 4, positive=True, maximum=50),
                   seed=r.get("seed", "int", 0, minimum=0),
                   profile_points=r.get("profile_points", "int", 7, minimum=2, maximum=50),
                   source=source, pair=tuple(PAPER_RATIO))
