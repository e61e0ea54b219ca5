"""The log categories of modelDescription.xml are honoured: loggingOn at fmi2Instantiate turns on
all of them, fmi2SetDebugLogging with a list switches exactly those, without one all of them.
Errors are reported whatever the setting (each explains an fmi2Error)."""
import ctypes

import pytest
from fmpy import read_model_description

from cosim.loop.fmu_instance import FmuError, FmuInstance
from controller_inputs import hover_inputs

CATEGORIES = ["logEvents", "logStatusError", "logAll"]


class CategoryLog(FmuInstance):
    """An instance that also records each log line's category."""

    def _log(self, name, status, category, message):
        self.categories = getattr(self, "categories", [])
        self.categories.append(category.decode())
        super()._log(name, status, category, message)


def set_debug_logging(inst, on, names):
    array = (ctypes.c_char_p * max(1, len(names)))(*[n.encode() for n in names])
    f = inst.slave.dll.fmi2SetDebugLogging
    f.argtypes = [ctypes.c_void_p, ctypes.c_int, ctypes.c_size_t, ctypes.c_void_p]
    return f(inst.component, on, len(names), array)


@pytest.mark.parametrize("name", ["plant", "hinf", "winf", "mission"])
def test_model_description_declares_the_categories(fmus, name):
    md = read_model_description(str(fmus[name]))
    assert [c.name for c in md.logCategories] == CATEGORIES


def test_logging_on_at_instantiate_means_all_categories(fmus):
    with CategoryLog(fmus["hinf"], logging_on=True) as on:
        assert on.categories == ["logEvents"] and "fmi2Instantiate: hinf instantiated" in on.messages[0]
    with CategoryLog(fmus["hinf"], logging_on=False) as off:
        assert off.messages == []


@pytest.mark.parametrize("on, names, events", [
    (1, ["logEvents"], True),
    (1, ["logStatusError"], False),          # another category only: no event lines
    (1, ["logAll"], True),
    (1, [], True),                           # no list: all
    (0, [], False),
    (0, ["logEvents"], False),
])
def test_set_debug_logging_switches_exactly_the_listed_categories(fmus, on, names, events):
    with CategoryLog(fmus["hinf"], logging_on=False) as inst:
        inst.categories = []
        if not on:
            assert set_debug_logging(inst, 1, []) == 0    # everything on first, then switch off
        assert set_debug_logging(inst, on, names) == 0
        inst.initialize(**hover_inputs())
        before = len(inst.categories)
        inst.do_step(0.0, 0.02)
        got = inst.categories[before:]
        assert got == (["logEvents"] if events else []), (on, names, got)


def test_switching_one_category_off_keeps_the_others(fmus):
    """logEvents off after logAll: no events; errors are still reported."""
    with CategoryLog(fmus["hinf"], logging_on=True) as inst:
        assert set_debug_logging(inst, 0, ["logEvents"]) == 0
        inst.initialize(**hover_inputs())
        before = len(inst.categories)
        inst.do_step(0.0, 0.02)
        assert inst.categories[before:] == []
        with pytest.raises(FmuError):
            inst.do_step(0.5, 0.004)
        assert inst.categories[-1] == "logStatusError"


def test_unknown_category_is_refused(fmus):
    with CategoryLog(fmus["plant"]) as inst:
        inst.categories = []
        assert set_debug_logging(inst, 1, ["logEvents", "logVerbose"]) == 3
        assert "categories[1] = 'logVerbose' is not a log category" in inst.messages[-1]


def test_switching_one_category_on_keeps_the_others_on(fmus):
    """After loggingOn (all on), switching logStatusError on does not switch logEvents off."""
    with CategoryLog(fmus["hinf"], logging_on=True) as inst:
        assert set_debug_logging(inst, 1, ["logStatusError"]) == 0
        inst.initialize(**hover_inputs())
        before = len(inst.categories)
        inst.do_step(0.0, 0.02)
        assert inst.categories[before:] == ["logEvents"]


# FMI 2.0 (2.2.4)'s standard categories: an importer may switch any of them on any FMU.
STANDARD = ["logEvents", "logSingularLinearSystems", "logNonlinearSystems", "logDynamicStateSelection",
            "logStatusWarning", "logStatusDiscard", "logStatusError", "logStatusFatal", "logStatusPending",
            "logAll"]
START = {"plant": {"q0": [0, 0, 0, 0, 0, 1.0, 0, 0, 0]}, "hinf": hover_inputs(), "winf": hover_inputs(), "mission": {}}


@pytest.mark.parametrize("name", ["plant", "hinf", "winf", "mission"])
@pytest.mark.parametrize("on", [1, 0])
def test_every_declared_and_standard_category_is_accepted_and_the_instance_stays_usable(fmus, name, on):
    """Each name alone, then all in one call: fmi2OK and no log line; then the instance still
    initializes and steps (an fmi2Error would have put it in the error state)."""
    declared = [c.name for c in read_model_description(str(fmus[name])).logCategories]
    with CategoryLog(fmus[name]) as inst:
        for category in [*declared, *STANDARD]:
            assert set_debug_logging(inst, on, [category]) == 0, category
        assert set_debug_logging(inst, on, STANDARD) == 0
        assert inst.messages == []
        inst.initialize(**START[name])
        assert inst.do_step(0.0, 4e-3) == 0


def test_standard_categories_leave_the_ones_this_fmu_logs_as_they_were(fmus):
    """logStatusWarning on, over all off, switches no logged category on (no event lines)."""
    with CategoryLog(fmus["hinf"], logging_on=False) as inst:
        inst.categories = []
        assert set_debug_logging(inst, 1, ["logStatusWarning", "logStatusDiscard"]) == 0
        inst.initialize(**hover_inputs())
        inst.do_step(0.0, 0.02)
        assert inst.categories == []
