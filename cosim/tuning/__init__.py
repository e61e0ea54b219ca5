"""Each control law's tuning names and default values, without the law itself: reading a
scenario's [tuning] section needs them, not CasADi."""

# The control laws by the names their FMUs, scenarios and the CLI use; in Table 2's column order.
CONTROLLERS = ("hinf", "winf")
