"""The library behind the command line: each command is a function with plain keyword
arguments, returning what it wrote (docs/api.md). The ones that fly are here; build, plot,
export, stability and calibrate are in the modules of those names. The CLI only maps its arguments onto
them, prints their results and chooses the exit code.

    from cosim import api
    flight = api.fly("paper", "hinf", "results", stop_time=5.0)
    flight.folder, flight.status, flight.indexes

Bad input raises one of api.bad_input_errors() before anything is written."""
from .campaign import CampaignResult, campaign
from .compare import Comparison, compare
from .errors import UsageError, bad_input_errors
from .flight import Flight, fly
from .regress import Outcome as RegressOutcome, regress

__all__ = ["fly", "Flight", "compare", "Comparison", "campaign", "CampaignResult", "regress", "RegressOutcome",
           "UsageError", "bad_input_errors"]
