"""The exceptions that mean the caller's input is wrong (the CLI's exit 2): whatever raises
them, nothing has been written."""


class UsageError(ValueError):
    """A bad argument or input folder; the message names it."""


def bad_input_errors():
    """The classes of bad input, from every module that raises one."""
    from ..crosscheck import CrossCheckError
    from ..link import LinkTooSlow
    from ..pil.session import TargetError
    from ..regression_reference import ReferenceError
    from ..results import OutputError
    from ..rrt import PlanningError
    from ..saved_runs import DamagedResults
    from ..scenario import ScenarioError
    from ..ssp import SspExportError
    from ..campaign.engine import SchedulerError
    from ..external_controller import ControllerInterfaceError
    return (ScenarioError, PlanningError, LinkTooSlow, SspExportError, UsageError, OutputError, DamagedResults,
            ReferenceError, CrossCheckError, TargetError, SchedulerError, ControllerInterfaceError)
