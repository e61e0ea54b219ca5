import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(Path(__file__).resolve().parent))


@pytest.fixture(scope="session")
def fmus():
    """The project's FMUs, built from source (an up-to-date build is reused)."""
    from cosim.artifacts import build_all
    return {r.name: r.path for r in build_all(log=lambda *_: None)}


@pytest.fixture(scope="session")
def pd_fmu(tmp_path_factory):
    """A user's controller FMU from another exporter: tests/fixtures/pd_controller.py built with
    pythonfmu (the test extra)."""
    pytest.importorskip("pythonfmu", reason="the test extra (pip install -e '.[test]') has pythonfmu")
    from pythonfmu.builder import FmuBuilder
    return FmuBuilder.build_FMU(Path(__file__).resolve().parent / "fixtures" / "pd_controller.py",
                                dest=tmp_path_factory.mktemp("pd"))


@pytest.fixture(scope="session")
def fmi3_fmus(fmus):
    """The FMI 3.0 twins of the project's FMUs (docs/platforms.md#fmi-3), built from them once
    per session, only for the tests that ask (an up-to-date build is reused). With the host's
    binary only: the tests fly that one, and the cross compiles would triple the build."""
    from cosim.artifacts import fmi3_twins
    return fmi3_twins(fmus, host_only=True)
