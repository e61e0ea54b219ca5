"""Users' controller FMUs that go wrong, built with pythonfmu from tests/fixtures/pd_controller.py's
law: each source below subclasses its PdController and breaks at t = 0.1 s."""
from pathlib import Path
import shutil

FIXTURES = Path(__file__).resolve().parent / "fixtures"
BREAKS = "the user's law broke at t = 0.1"
HOLD = """\
name = "hold"
stop_time = 0.3
[start]
q = [0.0, 0.0, 0.0, 0.5, 2.7, 1.0, 0.0, 0.0, 0.0]
[planner]
kind = "straight"
[[segment]]
kind = "hold"
start = 0.0
end = 0.3
target = [0.5, 2.7, 1.0]
"""   # a hover of 0.3 s, flown by each
SOURCES = {
    # an exception in do_step: pythonfmu returns fmi2Fatal
    "RaisingController": f"""
from pd_controller import PdController

class RaisingController(PdController):
    def do_step(self, current_time, step_size):
        if current_time >= 0.1:
            raise RuntimeError("{BREAKS}")
        return super().do_step(current_time, step_size)
""",
    # a step refused on finite inputs (do_step returns False)
    "RefusingController": """
from pd_controller import PdController

class RefusingController(PdController):
    def do_step(self, current_time, step_size):
        return current_time < 0.1 and super().do_step(current_time, step_size)
""",
    # a command beyond float32's range: the link makes it inf, the plant refuses it (a divergence)
    "HugeController": """
from pd_controller import PdController

class HugeController(PdController):
    def __init__(self, **kwargs):
        self.now = 0.0
        super().__init__(**kwargs)

    def _gamma(self, i):
        law = super()._gamma(i)
        return lambda: 1e300 if self.now >= 0.1 else law()

    def do_step(self, current_time, step_size):
        self.now = current_time + step_size
        return super().do_step(current_time, step_size)
""",
}


def build(folder, names=tuple(SOURCES)):
    """{class name: its FMU in folder}."""
    from pythonfmu.builder import FmuBuilder
    law = shutil.copy(FIXTURES / "pd_controller.py", folder)   # the builder imports the script beside it
    out = {}
    for name in names:
        script = Path(folder) / f"{name.lower()}.py"
        script.write_text(SOURCES[name])
        out[name] = Path(FmuBuilder.build_FMU(script, dest=folder, project_files=[law]))
    return out
