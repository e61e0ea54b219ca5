"""The FMUs and host libraries a wheel carries ready made (cosim/prebuilt.py reads them). Empty
in a checkout: tools/build_wheel.py fills this folder in its copy of the sources only."""
