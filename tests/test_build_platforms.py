"""A machine without a cross compiler still builds: the platform is left out with one line in
the build log, and the FMU is rebuilt once the compiler is there (the platforms built are an
input of the freshness digest)."""
import shutil
import zipfile

import pytest

from cosim.artifacts import build_all
from cosim.fmubuild import builder


def _binaries(path):
    with zipfile.ZipFile(path) as z:
        return sorted(n for n in z.namelist() if n.startswith("binaries/"))


@pytest.mark.skipif(shutil.which("x86_64-w64-mingw32-gcc") is None, reason="mingw-w64 is not installed")
def test_missing_cross_compiler_is_noted_and_its_arrival_rebuilds(tmp_path, monkeypatch):
    """On the mission FMU: the quickest to build, and built by the same code as the others."""
    monkeypatch.setenv("UAM_COSIM_BUILD_DIR", str(tmp_path / "home"))
    real = builder.available
    monkeypatch.setattr(builder, "available", lambda p: p.folder != "win64" and real(p))
    lines = []
    [first] = build_all(tmp_path / "out", names=["mission"], log=lines.append)
    assert first.rebuilt and "binaries/win64/mission.dll" not in _binaries(first.path)
    assert "binaries/linux64/mission.so" in _binaries(first.path)
    assert len(lines) == 1 and "without win64 (x86_64-w64-mingw32-gcc not found: apt-get install " \
        "gcc-mingw-w64-x86-64)" in lines[0]

    monkeypatch.setattr(builder, "available", real)
    [second] = build_all(tmp_path / "out", names=["mission"], log=lines.append)
    assert second.rebuilt and "binaries/win64/mission.dll" in _binaries(second.path)
    assert "without win64" not in lines[1]
    [third] = build_all(tmp_path / "out", names=["mission"], log=lines.append)
    assert not third.rebuilt and "up to date" in lines[2]
