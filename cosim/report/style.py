"""A controller's colour and label in the report: a registered law's own (cosim/laws/registry.py,
a matplotlib colour, given to the browser as hex), another controller (a user's FMU) its name
and a colour of matplotlib's default cycle."""
from matplotlib.colors import TABLEAU_COLORS, to_hex

from ..laws.registry import LAWS

_LAWS = {law.name: {"color": to_hex(law.colour), "label": law.label} for law in LAWS}
_CYCLE = list(TABLEAU_COLORS.values())


def style(name):
    name = str(name)
    return _LAWS.get(name) or {"color": _CYCLE[sum(map(ord, name)) % len(_CYCLE)], "label": name}
