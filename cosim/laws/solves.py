"""How the computed-torque map Gamma = pinv(B) w is solved (docs/pil.md#the-computed-torque-solve),
readable without CasADi (scenarios and the build read it):

- "normal-equations": (B'B) Gamma = B' w by LDL', as the paper writes it; the default. Its
  condition number is kappa(B)^2 (3.1e3 at hover), which float32 feels;
- "qr": Householder QR of B, then R Gamma = Q' w; the condition number stays kappa(B)'s.

A controller FMU and the firmware are built for one solve: the default's build is the
project's FMUs and ELF, another solve's is a variant built beside them (solve_folder)."""
SOLVES = ("normal-equations", "qr")
DEFAULT_SOLVE = SOLVES[0]


def solve_folder(solve):
    """The build home's subfolder of a solve's variant ('' for the default's)."""
    if solve not in SOLVES:
        raise ValueError(f"solve {solve!r}: expected one of {', '.join(SOLVES)}")
    return "" if solve == DEFAULT_SOLVE else f"solve-{solve}"


def variant_name(law, solve):
    """The name a law's FMU built with `solve` goes by among a flight's FMUs: the law's own for
    the default's solve, LAW@SOLVE for a variant's (campaign.json lists the FMUs by these names)."""
    return law if solve == DEFAULT_SOLVE else f"{law}@{solve}"
