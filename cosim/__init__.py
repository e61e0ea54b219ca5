"""Co-simulation of the aerial manipulator of "Robust optimal nonlinear control
strategies for an aerial manipulator": the model, the control laws, the FMU build
and the master algorithm."""

__version__ = "0.1.0"
