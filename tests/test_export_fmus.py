"""uam-cosim export-fmus DIR: the build home's FMUs as files for other tools, byte for byte;
a DIR holding one of those files is refused and left as it was."""
import subprocess
import sys
from pathlib import Path

import pytest

from cosim.artifacts import FMU_NAMES
from cosim.cli import main
from disks import run_on

ROOT = Path(__file__).resolve().parents[1]


def test_the_exported_fmus_are_the_build_home_s_byte_for_byte(fmus, tmp_path, capsys):
    out = tmp_path / "new" / "fmus"
    assert main(["export-fmus", str(out)]) == 0
    assert sorted(p.name for p in out.iterdir()) == sorted(f"{n}.fmu" for n in FMU_NAMES)
    for name, path in fmus.items():
        assert (out / f"{name}.fmu").read_bytes() == Path(path).read_bytes()
    assert capsys.readouterr().out.split() == [str(out / f"{n}.fmu") for n in FMU_NAMES]


def test_a_folder_holding_one_of_the_files_is_refused_and_left_alone(tmp_path, capsys):
    (tmp_path / "mission.fmu").write_bytes(b"the user's own mission")
    (tmp_path / "notes.txt").write_text("kept")
    assert main(["export-fmus", str(tmp_path)]) == 2
    assert "mission.fmu already exists; nothing was written" in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mission.fmu", "notes.txt"]
    assert (tmp_path / "mission.fmu").read_bytes() == b"the user's own mission"


def test_a_file_given_as_the_folder_is_refused(tmp_path, capsys):
    (tmp_path / "f").write_text("x")
    assert main(["export-fmus", str(tmp_path / "f")]) == 2
    assert "is a file, not a folder" in capsys.readouterr().err


def test_its_help_says_what_is_written_and_what_is_refused():
    out = subprocess.run([sys.executable, "-m", "cosim.cli", "export-fmus", "--help"], cwd=ROOT, capture_output=True,
                         text=True, env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"}).stdout
    for words in ("DIR/plant.fmu", "byte for byte", "prebuilt", "refused (exit 2)", "nothing is written", "Simulink"):
        assert words in " ".join(out.split())


def test_a_failed_arm_export_takes_back_its_files_and_the_folders_it_made(fmus, tmp_path):
    """The second FMU has no aarch64 binary: the first copy and the new folders go, the
    existing parent stays as it was."""
    import zipfile
    import pytest
    from cosim.exports.arm_archive import ArmArchiveError
    from cosim.exports.fmu_files import write_fmu_files
    no_arm = tmp_path / "no-arm.fmu"
    with zipfile.ZipFile(fmus["plant"]) as z, zipfile.ZipFile(no_arm, "w") as w:
        for item in z.infolist():
            if "aarch64" not in item.filename:
                w.writestr(item, z.read(item))
    (tmp_path / "mine.txt").write_text("kept")
    out = tmp_path / "new" / "arm"
    with pytest.raises(ArmArchiveError):
        write_fmu_files(out, {"plant": fmus["plant"], "hinf": no_arm}, arm=True)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mine.txt", "no-arm.fmu"]


def test_export_fmus_arm_without_arm_binaries_says_what_to_install_not_internal_error(fmus, tmp_path, monkeypatch, capsys):
    import zipfile
    from cosim.exit_codes import EXIT_INTERNAL
    no_arm = tmp_path / "no-arm.fmu"
    with zipfile.ZipFile(fmus["plant"]) as z, zipfile.ZipFile(no_arm, "w") as w:
        for item in z.infolist():
            if "aarch64" not in item.filename:
                w.writestr(item, z.read(item))
    monkeypatch.setattr("cosim.artifacts.fmu_paths", lambda: {"plant": fmus["plant"], "hinf": no_arm})
    out = tmp_path / "arm"
    assert main(["export-fmus", str(out), "--arm"]) == EXIT_INTERNAL
    err = capsys.readouterr().err
    assert err.startswith("error: no-arm.fmu has no binaries/aarch64-linux/ binary") and "gcc-aarch64-linux-gnu" in err
    assert not out.exists()


@pytest.mark.parametrize("disk", ["read-only", "full", "small", "under a file"])
def test_a_folder_that_cannot_take_the_fmus_is_bad_input_and_left_as_it_was(fmus, tmp_path, disk):
    """Refused before anything is copied (exit 2, the path named), not 'not written after the
    flight' (4): a read-only disk, a full one, one without room for the copies, a path under a
    regular file. Nothing is left there, not even the folders the probe made."""
    disk_folder = tmp_path / "disk"
    disk_folder.mkdir()
    if disk == "under a file":
        (disk_folder / "a-file").write_text("the user's file\n")
        out = disk_folder / "a-file" / "fmus"
        p = subprocess.run([sys.executable, "-m", "cosim.cli", "export-fmus", str(out)], capture_output=True, text=True)
        code, err, left = p.returncode, p.stderr, sorted(x.name for x in disk_folder.iterdir())
        assert (disk_folder / "a-file").read_text() == "the user's file\n"
    else:
        out = disk_folder / "new" / "fmus"
        code, _, err, left = run_on(disk, disk_folder, ["export-fmus", str(out)])
    assert code == 2, err
    assert f"export-fmus: {out}" in err and "nothing was written" in err and "Traceback" not in err
    assert left == {"read-only": [], "full": ["fill"], "small": [], "under a file": ["a-file"]}[disk]
