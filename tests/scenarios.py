"""Small scenarios for the tests, as the TOML tables a user would write."""
import copy

from cosim import scenario

HOVER = {
    "name": "hover",
    "stop_time": 1.0,
    "start": {"q": [0.0, 0.0, 0.0, 0.5, 2.7, 1.0, 0.0, 0.0, 0.0]},
    "segment": [{"kind": "hold", "start": 0.0, "end": 1.0, "target": [0.5, 2.7, 1.0]}],
}

CLIMB = {
    "name": "climb",
    "stop_time": 10.0,
    "start": {"q": [0.0, 0.0, 0.0, 0.5, 2.7, 0.0, 0.0, 0.0, 0.0]},
    "planner": {"kind": "straight"},
    "segment": [{"kind": "move", "start": 0.0, "end": 6.0, "target": [0.5, 2.7, 1.0]},
                {"kind": "hold", "start": 6.0, "end": 10.0}],
}


def make(base, **changes):
    """A Scenario from a base table with top-level or [table].key changes ("link.mode": ...)."""
    table = copy.deepcopy(base)
    for key, value in changes.items():
        if "." in key:
            section, field = key.split(".")
            table.setdefault(section, {})[field] = value
        else:
            table[key] = value
    return scenario.parse(table, base["name"])
