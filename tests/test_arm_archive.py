"""The ARM-only FMU (cosim/exports/arm_archive.py, `uam-cosim export-fmus DIR --arm`) is what FMPy
on aarch64 Linux loads: FMPy's own loader, run by an aarch64 Python under qemu-user, flies each
of the five and gives the
x86_64 binaries' outputs to the bit (aarch64 glibc's libm agrees with x86_64's:
docs/platforms.md#platform-tolerance), while the standard archive sends it to binaries/linux64,
where the x86_64 binary is. The aarch64 Python is Debian's, unpacked by
tools/arm64_python/make_sysroot.sh (.ci/run makes it)."""
import json
import os
from pathlib import Path
import shutil
import subprocess
import sys
import zipfile

import fmpy
import pytest

from cosim.exports.arm_archive import ArmArchiveError, arm_only_archive, is_aarch64_elf

ROOT = Path(__file__).resolve().parents[1]
ARM_PYTHON_ROOT = Path(os.environ.get("UAM_ARM64_PYTHON_ROOT", "/opt/uam-cosim-arm64-python"))
FLIGHT = Path(__file__).resolve().parent / "arm_fmpy_flight.py"
STEPS = 25                  # 0.1 s at 4 ms: every FMU's outputs move
NAMES = ("plant", "hinf", "winf", "lqr", "mission")


def _cases(fmus, folder, suffix):
    """The flight script's cases for the FMUs unzipped under `folder`."""
    cases = []
    for name in NAMES:
        d = folder / f"{name}{suffix}"
        md = fmpy.read_model_description(str(d / "modelDescription.xml"))
        outputs = [v.valueReference for v in md.modelVariables if v.causality == "output"]
        cases.append({"label": f"{name}{suffix}", "dir": str(d), "guid": md.guid,
                      "id": md.coSimulation.modelIdentifier, "outputs": outputs})
    return cases


def _run(python, cases, env=None):
    proc = subprocess.run([*python, str(FLIGHT), json.dumps(cases), str(STEPS)], capture_output=True,
                          text=True, timeout=600, env=env)
    assert proc.returncode == 0, proc.stderr[-2000:]
    # FMPy prints its own notes to stdout too (on ARM: its x86_64 logging helper not loaded)
    rows = [json.loads(line) for line in proc.stdout.splitlines() if line.startswith("{")]
    return {r["label"]: r for r in rows}


@pytest.fixture(scope="module")
def unzipped(fmus, tmp_path_factory):
    """Each FMU as built and its ARM-only copy (`uam-cosim export-fmus DIR --arm`), unzipped side
    by side."""
    from cosim.cli import main
    folder = tmp_path_factory.mktemp("arm")
    assert main(["export-fmus", str(folder / "exported"), "--arm"]) == 0
    for name in NAMES:
        arm = folder / f"{name}-arm.fmu"
        (folder / "exported" / f"{name}.fmu").rename(arm)
        for path, suffix in ((fmus[name], ""), (arm, "-arm")):
            with zipfile.ZipFile(path) as z:
                z.extractall(folder / f"{name}{suffix}")
    return folder


def test_the_arm_only_copy_holds_the_aarch64_binary_in_linux64_and_the_rest_unchanged(fmus, unzipped):
    for name in NAMES:
        with zipfile.ZipFile(fmus[name]) as full, zipfile.ZipFile(unzipped / f"{name}-arm.fmu") as arm:
            binaries = [n for n in arm.namelist() if n.startswith("binaries/")]
            assert binaries == [f"binaries/linux64/{name}.so"]
            assert arm.read(binaries[0]) == full.read(f"binaries/aarch64-linux/{name}.so")
            assert is_aarch64_elf(arm.read(binaries[0]))
            rest = sorted(n for n in full.namelist() if not n.startswith("binaries/"))
            assert sorted(n for n in arm.namelist() if not n.startswith("binaries/")) == rest
            assert all(arm.read(n) == full.read(n) for n in rest)


def test_the_x86_64_binary_is_not_taken_for_an_arm_one(fmus, tmp_path):
    with zipfile.ZipFile(fmus["plant"]) as z:
        assert not is_aarch64_elf(z.read("binaries/linux64/plant.so"))


def test_an_fmu_without_an_arm_binary_or_an_existing_output_is_refused(fmus, tmp_path):
    no_arm = tmp_path / "no-arm.fmu"
    with zipfile.ZipFile(fmus["plant"]) as z, zipfile.ZipFile(no_arm, "w") as w:
        for item in z.infolist():
            if "aarch64" not in item.filename:
                w.writestr(item, z.read(item))
    with pytest.raises(ArmArchiveError, match="gcc-aarch64-linux-gnu"):
        arm_only_archive(no_arm, tmp_path / "out.fmu")
    assert not (tmp_path / "out.fmu").exists()
    mine = tmp_path / "mine.fmu"
    mine.write_bytes(b"the user's")
    with pytest.raises(ArmArchiveError, match="already exists"):
        arm_only_archive(fmus["plant"], mine)
    assert mine.read_bytes() == b"the user's"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mine.fmu", "no-arm.fmu"]


def _arm_python():
    if shutil.which("qemu-aarch64") is None:
        pytest.skip("qemu-aarch64 not found: apt-get install qemu-user")
    python = ARM_PYTHON_ROOT / "usr" / "bin" / "python3.11"
    if not python.is_file():
        pytest.skip(f"no aarch64 Python in {ARM_PYTHON_ROOT}: run tools/arm64_python/make_sysroot.sh")
    return ["qemu-aarch64", "-L", str(ARM_PYTHON_ROOT), str(python)]


def test_fmpy_on_aarch64_flies_the_arm_only_fmus_as_x86_64_flies_the_standard_ones(fmus, unzipped, tmp_path):
    arm_python = _arm_python()
    # FMPy itself, from the host's installation (pure Python), and nothing else of the host's
    (tmp_path / "fmpy").symlink_to(Path(fmpy.__file__).parent)
    env = {"PATH": os.environ.get("PATH", ""), "PYTHONPATH": str(tmp_path), "PYTHONNOUSERSITE": "1"}
    on_arm = _run(arm_python, _cases(fmus, unzipped, "-arm") + _cases(fmus, unzipped, ""), env)
    on_host = _run([sys.executable], _cases(fmus, unzipped, ""))
    for name in NAMES:
        host, arm, standard = on_host[name], on_arm[f"{name}-arm"], on_arm[name]
        assert host["platform"] == "linux64" and "error" not in host, host
        assert arm.get("platform") == "linux64", arm          # fmpy.platform on aarch64
        assert arm["outputs"] == host["outputs"], name         # bit for bit, as JSON floats round-trip
        # the standard archive: FMPy on ARM looks in binaries/linux64 and finds the x86_64 file
        assert f"binaries/linux64/{name}.so" in standard.get("error", ""), standard
