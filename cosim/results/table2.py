"""Table 2 for any number of controllers: each run's indexes in a column, and the ratio of each
controller's index to a baseline's (docs/controllers.md#performance-indexes). With the default
baseline, W-infinity, H-infinity's ratio is the paper's ratio column, printed beside it.

Table 2's rows are spelled here once: their key in a run's indexes, their label, their column
in a campaign's runs.parquet and the paper's ratio."""
from dataclasses import dataclass
import math

from ..columns import QC_NAMES
from ..laws.registry import PAPER_RATIO


@dataclass(frozen=True)
class Index:
    key: str             # in a run's indexes: indexes["ISE"][key], or indexes["IADU"]
    label: str           # Table 2's row
    column: str          # runs.parquet's column
    paper_ratio: float   # the paper's H-infinity / W-infinity

    def of(self, indexes):
        return indexes["IADU"] if self.key == "IADU" else indexes["ISE"][self.key]


_PAPER = {"IADU": 1.30, "psi": 6.63, "x": 21.2, "y": 3.08, "z": 1.52, "b1": 2.72, "b2": 8.29, "b3": 10.8}
INDEXES = tuple([Index(n, f"ISE {n}", f"ISE_{n}", _PAPER[n]) for n in QC_NAMES]
                + [Index("IADU", "IADU", "IADU", _PAPER["IADU"])])
DEFAULT_BASELINE = PAPER_RATIO[1]


def baseline_of(controllers, baseline=None):
    """The ratios' denominator: the one asked for, else W-infinity when flown, else the last
    controller (by name)."""
    if baseline is not None:
        return baseline
    return DEFAULT_BASELINE if DEFAULT_BASELINE in controllers else str(list(controllers)[-1])


def ratio(value, base):
    """value / base; NaN (null in table2.json) where there is none: a baseline's index that is 0
    or not finite (inf here would read as infinitely worse)."""
    return value / base if math.isfinite(base) and base > 0 else math.nan


def ratio_text(value, base):
    """A ratio as Table 2 prints it, or n/a with the reason."""
    if not (math.isfinite(base) and base > 0):
        return f"n/a (baseline's index is {base:g})"
    if not math.isfinite(value):
        return f"n/a (index is {value:g})"
    return f"{value / base:.3g}"


@dataclass
class Table2:
    controllers: tuple       # the columns, in order
    labels: dict             # {controller: label}
    baseline: str            # the ratios' denominator
    values: dict             # {index label: {controller: value}}

    def compared(self):
        """The controllers with a ratio column: all but the baseline."""
        return tuple(c for c in self.controllers if c != self.baseline)

    def paper_column(self):
        """The controller whose ratio is the paper's (H-infinity over W-infinity), or None."""
        top, bottom = PAPER_RATIO
        return top if bottom == self.baseline and top in self.controllers else None

    def ratio(self, index, controller):
        row = self.values[index]
        return ratio(row[controller], row[self.baseline])

    def rows(self):
        """table2.json's rows: each controller's value, `ratios` {controller: ratio to the
        baseline}; `ratio` and `paper_ratio` are the paper's pair where the table has it."""
        out, paper = [], self.paper_column()
        for index in INDEXES:
            row = {"index": index.label, **self.values[index.label],
                   "ratios": {c: self.ratio(index.label, c) for c in self.compared()}}
            if paper:
                row.update(ratio=self.ratio(index.label, paper), paper_ratio=index.paper_ratio)
            out.append(row)
        return out

    def markdown(self, statuses=None):
        """statuses: {controller: "completed" | "diverged" | "failed"} (run.json's)."""
        base, paper = self.labels[self.baseline], self.paper_column()
        head = ["index", *(self.labels[c] for c in self.controllers),
                *(f"{self.labels[c]} / {base}" for c in self.compared())]
        if paper:
            head.append("paper's ratio")
        lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
        for index in INDEXES:
            row = self.values[index.label]
            cells = [index.label, *(f"{row[c]:.4g}" for c in self.controllers),
                     *(ratio_text(row[c], row[self.baseline]) for c in self.compared())]
            if paper:
                cells.append(f"{index.paper_ratio:g}")
            lines.append("| " + " | ".join(cells) + " |")
        return "\n".join(lines) + "\n" + status_notes(statuses or {})


def status_notes(statuses):
    """The lines under a table that say which runs diverged or failed."""
    diverged = [c for c, v in statuses.items() if v == "diverged"]
    failed = [c for c, v in statuses.items() if v == "failed"]
    lines = []
    if diverged:
        lines.append(f"\nA run diverged ({', '.join(diverged)}): its indexes cover only the time before it.")
    if failed:
        lines.append(f"\nA run failed ({', '.join(failed)}; see its run.json): no control result, "
                     "its indexes are absent.")
    return "".join(line + "\n" for line in lines)


def table2(indexes, labels=None, baseline=None):
    """indexes: {controller: a run's indexes}, in column order; labels: {controller: label}
    (default: the names); baseline: the ratios' denominator (default W-infinity when flown,
    else the last column)."""
    controllers = tuple(indexes)
    baseline = baseline_of(controllers, baseline)
    if baseline not in controllers:
        raise ValueError(f"the baseline {baseline!r} is not among the controllers {', '.join(controllers)}")
    values = {index.label: {c: float(index.of(indexes[c])) for c in controllers} for index in INDEXES}
    return Table2(controllers, {c: (labels or {}).get(c, c) for c in controllers}, baseline, values)
