"""What a campaign varies that a user's controller FMU would not see. Such an FMU is given the
scenario's Ts alone, where it declares one (docs/interfaces.md#your-own-controller): a factor
or a [base] value on the controllers' model copy, or on Ts where the FMU has none, would
reach our laws and silently not the FMU, so the campaign refuses it."""


def unreached(controllers, target):
    """Why `target` (a factor's or [base]'s path) does not reach a user's FMU among the
    controllers; None when it reaches every controller it is meant for."""
    fmus = [c for c in controllers if hasattr(c, "path")]
    if not fmus:
        return None
    if target.startswith("controller.model."):
        return (f"{target} is the model copy of our laws; {', '.join(map(str, fmus))} takes no model parameters "
                "(a user's FMU keeps its own parameters' start values), so the factor would not reach it: "
                "vary plant.* instead, or fly the FMU in a campaign of its own")
    if target == "controller.Ts":
        blind = [str(c) for c in fmus if not c.declares_Ts]
        if blind:
            return (f"{', '.join(blind)} declares no Ts parameter, so it would not learn the sampling period "
                    "the factor sets: declare Ts in the FMU, or leave it out of this campaign")
    return None
