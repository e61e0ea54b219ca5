"""copy_to_new_file (cosim/new_file.py), the copy export-fmus and build_wheel write with: never
over what is there, and no half-written file when the copy fails."""
import errno
import shutil
import sys
from pathlib import Path

import pytest

from cosim.exit_codes import EXIT_INTERNAL
from cosim.new_file import copy_to_new_file

ROOT = Path(__file__).resolve().parents[1]


def full_disk_after(n):
    """A shutil.copyfileobj that writes n bytes, then fails as a full disk does."""
    def copy(src, dst, *args):
        dst.write(src.read(n))
        raise OSError(errno.ENOSPC, "No space left on device")
    return copy


def test_a_copy_is_byte_for_byte(tmp_path):
    (tmp_path / "a").write_bytes(b"x" * 100_000)
    assert copy_to_new_file(tmp_path / "a", tmp_path / "b").read_bytes() == b"x" * 100_000


def test_a_file_or_a_dangling_symlink_there_is_left_alone(tmp_path):
    (tmp_path / "a").write_bytes(b"new")
    (tmp_path / "b").write_bytes(b"the user's")
    (tmp_path / "link").symlink_to(tmp_path / "nowhere")
    for name in ("b", "link"):
        with pytest.raises(FileExistsError):
            copy_to_new_file(tmp_path / "a", tmp_path / name)
    assert (tmp_path / "b").read_bytes() == b"the user's"
    assert not (tmp_path / "nowhere").exists()


def test_a_failed_copy_leaves_no_half_file(tmp_path, monkeypatch):
    (tmp_path / "a").write_bytes(b"x" * 100_000)
    monkeypatch.setattr(shutil, "copyfileobj", full_disk_after(10))
    with pytest.raises(OSError):
        copy_to_new_file(tmp_path / "a", tmp_path / "b")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a"]


def test_build_wheel_that_cannot_finish_the_copy_leaves_no_half_wheel_in_out(tmp_path, monkeypatch, capsys):
    """A full disk while the wheel is copied into --out: exit 4 (internal), and no truncated
    wheel in --out that pip would later find, or that would block the next run."""
    sys.path.insert(0, str(ROOT / "tools"))
    import build_wheel
    monkeypatch.setattr(build_wheel, "stage_sources", lambda staging: staging)
    monkeypatch.setattr(build_wheel, "prebuild", lambda *a: {"fmus": {}, "libraries": {}})

    def pip_wheel(cmd, **kwargs):
        wheels = Path(cmd[cmd.index("-w") + 1])
        wheels.mkdir()
        (wheels / "uam_cosim-0-py3-none-any.whl").write_bytes(b"PK" + b"\0" * 100_000)
        return type("Done", (), {"returncode": 0, "stdout": "", "stderr": ""})()
    monkeypatch.setattr(build_wheel.subprocess, "run", pip_wheel)
    monkeypatch.setattr("cosim.artifacts.build_all", lambda **kw: [])
    monkeypatch.setattr(shutil, "copyfileobj", full_disk_after(1000))
    out = tmp_path / "dist"
    out.mkdir()
    assert build_wheel.main(["--out", str(out)]) == EXIT_INTERNAL
    assert "wheel failed" in capsys.readouterr().err
    assert list(out.iterdir()) == []
