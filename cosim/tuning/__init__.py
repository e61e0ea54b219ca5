"""Each control law's tuning names and default values, without the law itself: reading a
scenario's [tuning] section needs them, not CasADi."""
