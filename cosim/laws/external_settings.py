"""The scenario settings a user's controller FMU would not see, refused by every command that
flies one (run, compare, regress, a campaign) instead of silently applied to our laws alone.

Such an FMU is given the scenario's Ts where it declares one, and nothing else
(docs/interfaces.md#your-own-controller). So the laws' model copy ([controller.model], a model
mismatch), their computed-torque solve (controller.solve) and, where it declares no Ts, a period
other than the default would reach the laws and not the FMU. calibrate and --target fly our
laws alone; the exports (export-ssp) take the laws alone."""
from .external import ExternalController
from .solves import DEFAULT_SOLVE

MODEL, SOLVE, TS = "controller.model", "controller.solve", "controller.Ts"

# What to do instead, in a scenario flown by the FMU and in a campaign that varies the setting.
_INSTEAD = {
    MODEL: ("drop [controller.model] to fly it (the plant's parameters are in [plant])",
            "vary plant.* instead, or fly the FMU in a campaign of its own"),
    SOLVE: (f"leave controller.solve at its default {DEFAULT_SOLVE!r} to fly it",
            "fly the FMU in a campaign of its own"),
    TS: ("declare Ts in the FMU, or leave controller.Ts at its default {default:g} s to fly it",
         "declare Ts in the FMU, or leave it out of this campaign"),
}


def unseen(controllers, target, in_campaign=False):
    """Why `target` (a path into the scenario's table, as a campaign factor names it) would not
    reach a user's FMU among the controllers, and what to do instead; None when it reaches every
    controller it is meant for."""
    fmus = [str(c) for c in controllers if isinstance(c, ExternalController)]
    if target == MODEL or target.startswith(MODEL + "."):
        kind, why = MODEL, (f"{', '.join(fmus)} takes no model parameters (a user's FMU keeps its own parameters' "
                            "start values), so our laws' model copy would not reach it")
    elif target == SOLVE:
        kind, why = SOLVE, f"{', '.join(fmus)} computes its own Gamma, so our laws' computed-torque solve would not reach it"
    elif target == TS:
        fmus = [str(c) for c in controllers if isinstance(c, ExternalController) and not c.declares_Ts]
        kind, why = TS, f"{', '.join(fmus)} declares no Ts parameter, so it would not learn the sampling period"
    else:
        return None
    if not fmus:
        return None
    from ..scenario import DEFAULT_TS
    return f"{why}: {_INSTEAD[kind][in_campaign].format(default=DEFAULT_TS)}"


def settings(scenario):
    """[(target, value)] of what the scenario sets that may reach our laws alone: each
    [controller.model] entry, and a solve or a Ts other than the default."""
    from ..scenario import DEFAULT_TS
    out = [(f"{MODEL}.{k}", v[0] if len(v) == 1 else v) for k, v in scenario.controller_model.items()]
    if scenario.solve != DEFAULT_SOLVE:
        out.append((SOLVE, scenario.solve))
    if scenario.Ts != DEFAULT_TS:
        out.append((TS, scenario.Ts))
    return out


def first_unseen(scenario, controllers):
    """'target = value: why' of the scenario's first setting a user's FMU among the controllers
    would not see; None when there is none."""
    for target, value in settings(scenario):
        why = unseen(controllers, target)
        if why:
            return f"{target} = {value!r}: {why}"
    return None


def refuse_unseen(scenario, controllers):
    """Bad input (ScenarioError, exit 2), before anything flies or is written, when the scenario
    sets what a user's FMU among the controllers would not see; one line naming both."""
    from ..scenario import ScenarioError
    problem = first_unseen(scenario, controllers)
    if problem:
        raise ScenarioError(f"scenario {scenario.source}: {problem}")


def refuse_off_host(controllers, target):
    """Bad input (ControllerInterfaceError, exit 2) before anything is built or written: a board
    (target, a parsed --target: cosim/pil/session.py) runs our laws' firmware, so a user's FMU
    flies on the host only."""
    from .external import ControllerInterfaceError
    fmus = [c for c in controllers if isinstance(c, ExternalController)]
    if fmus and target.board:
        raise ControllerInterfaceError(f"{fmus[0].label}: flies on the host only (--target {target} runs our "
                                       "laws' firmware)")
