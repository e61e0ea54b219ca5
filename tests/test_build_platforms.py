"""A machine without a cross compiler still builds: the platform is left out with one line in
the build log, and the FMU is rebuilt once the compiler is there (the platforms built are an
input of the freshness digest)."""
import os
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
    first, lines = _build_mission(tmp_path)
    assert first.rebuilt and "binaries/win64/mission.dll" not in _binaries(first.path)
    assert "binaries/linux64/mission.so" in _binaries(first.path)
    assert lines[0] == "mission: building (CasADi's C, compiled for linux64, aarch64-linux) ..."
    assert len(lines) == 2 and "without win64 (x86_64-w64-mingw32-gcc not found: apt-get install " \
        "gcc-mingw-w64-x86-64)" in lines[1]

    monkeypatch.setattr(builder, "available", real)
    second, lines = _build_mission(tmp_path)
    assert second.rebuilt and "binaries/win64/mission.dll" in _binaries(second.path)
    assert "compiled for linux64, win64, aarch64-linux" in lines[0] and "without win64" not in lines[-1]
    third, lines = _build_mission(tmp_path)
    assert not third.rebuilt and len(lines) == 1 and "up to date" in lines[0]   # no "building" line


def _build_mission(tmp_path):
    """The mission FMU built into tmp_path/out, and the lines that build logged."""
    lines = []
    [built] = build_all(tmp_path / "out", names=["mission"], log=lines.append)
    return built, lines


def _tool_folder(tmp_path, **scripts):
    """A PATH of its own: the host's gcc, as and ld, and the given scripts by name; no cross
    compiler unless given."""
    folder = tmp_path / "bin"
    folder.mkdir()
    for tool in {"gcc", "as", "ld", "sh"} - set(scripts):
        (folder / tool).symlink_to(shutil.which(tool))
    for name, text in scripts.items():   # new files, never written through a link
        (folder / name).write_text(text)
        (folder / name).chmod(0o755)
    return folder


BROKEN = {"--version fails": "#!/bin/sh\necho 'cc1: cannot execute: no such file' >&2\nexit 1\n",
          "compiles nothing": "#!/bin/sh\nif [ \"$1\" = --version ]; then echo 'mingw 12 (broken)'; exit 0; fi\n"
                              "echo 'cc1: cannot execute: no such file' >&2\nexit 1\n"}


@pytest.mark.parametrize("how", list(BROKEN))
def test_a_broken_cross_compiler_leaves_its_platform_out_with_its_error(tmp_path, monkeypatch, how):
    """A cross compiler on PATH that fails (a broken install) is optional like a missing one:
    linux64 is built, the log says why win64 is not; the next build finds it up to date (not
    rebuilt each time); mended (the real compiler in its place), the FMU is rebuilt with it."""
    monkeypatch.setenv("UAM_COSIM_BUILD_DIR", str(tmp_path / "home"))
    real = shutil.which("x86_64-w64-mingw32-gcc")
    tools = _tool_folder(tmp_path, **{"x86_64-w64-mingw32-gcc": BROKEN[how]})
    monkeypatch.setenv("PATH", str(tools))
    first, lines = _build_mission(tmp_path)
    assert first.rebuilt and _binaries(first.path) == ["binaries/linux64/mission.so"]
    assert "without win64 (x86_64-w64-mingw32-gcc " in lines[-1] and "cc1: cannot execute" in lines[-1], lines
    assert "aarch64-linux (aarch64-linux-gnu-gcc not found" in lines[-1]
    second, lines = _build_mission(tmp_path)
    assert not second.rebuilt and len(lines) == 1 and "up to date" in lines[0]
    if real is None:
        pytest.skip("mingw-w64 is not installed: the mended compiler cannot be tried")
    (tools / "x86_64-w64-mingw32-gcc").unlink()
    (tools / "x86_64-w64-mingw32-gcc").symlink_to(real)
    third, lines = _build_mission(tmp_path)
    assert third.rebuilt and "binaries/win64/mission.dll" in _binaries(third.path)
    assert "without win64" not in lines[-1]


def test_another_compiler_version_or_flags_make_the_fmu_out_of_date(tmp_path, monkeypatch):
    """The digest holds each compiler's version and the flags: a gcc that says another version
    (an upgrade, in the same process too), the project's own flags or a platform's flags
    changed (compile or link flags), and the FMU is rebuilt; unchanged, it is up to date."""
    import dataclasses
    monkeypatch.setenv("UAM_COSIM_BUILD_DIR", str(tmp_path / "home"))
    out = tmp_path / "out"
    assert build_fmu_mission(out).rebuilt
    assert not build_fmu_mission(out).rebuilt
    host_gcc = shutil.which("gcc")
    upgraded = _tool_folder(tmp_path, gcc=f"#!/bin/sh\nif [ \"$1\" = --version ]; then echo 'gcc (upgraded) 99.1'; "
                                          f"exit 0; fi\nexec {host_gcc} \"$@\"\n")
    monkeypatch.setenv("PATH", f"{upgraded}{os.pathsep}{os.environ['PATH']}")
    assert build_fmu_mission(out).rebuilt, "another compiler version: out of date"
    assert not build_fmu_mission(out).rebuilt
    monkeypatch.setattr(builder, "OWN_CFLAGS", builder.OWN_CFLAGS + ["-DUAM_COSIM_FLAG_CHANGED"])
    assert build_fmu_mission(out).rebuilt, "other project flags: out of date"
    host = dataclasses.replace(builder.HOST, compile_flags=builder.HOST.compile_flags + ("-DUAM_COSIM_PLATFORM",))
    monkeypatch.setattr(builder, "PLATFORMS", (host, *builder.PLATFORMS[1:]))
    monkeypatch.setattr(builder, "HOST", host)
    assert build_fmu_mission(out).rebuilt, "other platform flags: out of date"
    assert not build_fmu_mission(out).rebuilt
    # the sibling: the platform's link flags (-Wl,-O1 changes nothing but the flags themselves)
    linked = dataclasses.replace(host, link_flags=host.link_flags + ("-Wl,-O1",))
    monkeypatch.setattr(builder, "PLATFORMS", (linked, *builder.PLATFORMS[1:]))
    monkeypatch.setattr(builder, "HOST", linked)
    assert build_fmu_mission(out).rebuilt, "other link flags: out of date"
    assert not build_fmu_mission(out).rebuilt


def build_fmu_mission(out):
    [result] = build_all(out, names=["mission"], log=lambda *_: None)
    return result
