"""The exceptions that mean the caller's input is wrong (the CLI's exit 2): whatever raises
them, nothing has been written."""


class UsageError(ValueError):
    """A bad argument or input folder; the message names it."""


def keeping(interrupt, what):
    """A KeyboardInterrupt (Ctrl-C, or SIGTERM as the CLI raises it) marked with what the
    interrupted command leaves on disk, for the CLI's one line (its default speaks of runs)."""
    interrupt.kept = what
    return interrupt


def bad_input_errors():
    """The classes of bad input, from every module that raises one."""
    from ..exports.crosscheck import CrossCheckError
    from ..exports.crosscheck_replay import WinePrefixNotOurs
    from ..exports.fmu_files import ExportClash
    from ..loop.link import LinkTooSlow
    from ..pil.session import TargetError
    from ..regression.reference import ReferenceError
    from ..results.folders import OutputError
    from ..rrt import PlanningError
    from ..results.saved_runs import DamagedResults
    from ..scenario import ScenarioError
    from ..exports.ssp import SspExportError
    from ..laws.external import ControllerInterfaceError
    from ..report.folder_data import ReportError
    return (ScenarioError, PlanningError, LinkTooSlow, SspExportError, UsageError, OutputError, DamagedResults,
            ReferenceError, CrossCheckError, TargetError, ControllerInterfaceError, ReportError,
            ExportClash, WinePrefixNotOurs) + _campaign_errors()


def _campaign_errors():
    """The campaign's bad input; none without the [campaign] extra, where no campaign starts."""
    try:
        from ..campaign.engine import SchedulerError
    except ImportError:
        return ()
    return (SchedulerError,)
