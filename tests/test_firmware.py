"""The PIL firmware's build: from a clean folder, with no double-precision arithmetic (the
Cortex-M4F's FPU is single precision; doubles would run in software), within the STM32F405's
memory; and the instruction count its SysTick gives under QEMU's -icount."""
import json
import socket
import struct
import subprocess
import tempfile
from pathlib import Path

import pytest

from pil_harness import tools_or_skip

HERE = Path(__file__).resolve().parent


@pytest.fixture(scope="module")
def clean_build(tmp_path_factory):
    tools_or_skip()
    from cosim.fmubuild.firmware import build_firmware
    home = tmp_path_factory.mktemp("home")
    return build_firmware(home=home, log=lambda *_: None)


def test_the_firmware_builds_from_a_clean_tree_with_no_double_routine(clean_build):
    from cosim.fmubuild.firmware import _no_double_routines
    elf = clean_build
    assert elf.is_file() and (elf.parent / "uam_pil.map").is_file()
    assert _no_double_routines(elf) == []
    symbols = subprocess.run(["arm-none-eabi-nm", str(elf)], capture_output=True, text=True, check=True).stdout
    for law in ("hinf_sample", "winf_sample", "link_encode_float", "link_decode_any"):
        assert f" {law}" in symbols
    assert " link_encode\n" not in symbols      # the host's double API is compiled out


def test_the_double_check_finds_software_doubles(tmp_path):
    """The check must see what it guards against: a double multiply links __aeabi_dmul."""
    tools_or_skip()
    from cosim.fmubuild.firmware import TARGET, _no_double_routines
    src = tmp_path / "doubles.c"
    src.write_text("volatile double a = 1.5, b = 2.5;\nint main(void) { a = a * b; return (int)a; }\n")
    elf = tmp_path / "doubles.elf"
    subprocess.run(["arm-none-eabi-gcc", *TARGET, "-O2", "-specs=nano.specs", "-specs=nosys.specs", str(src),
                    "-o", str(elf)], check=True, capture_output=True)
    found = _no_double_routines(elf)
    assert "__aeabi_dmul" in found or "__muldf3" in found, found


def test_a_double_math_call_fails_the_build_unless_mapped_to_float(tmp_path):
    """CasADi's C calls sin, cos, sqrt: with the warnings as errors that is a failed build,
    and float_math.h (included ahead of the generated code) is what makes it float."""
    tools_or_skip()
    from cosim.build_paths import firmware_sources_dir
    from cosim.fmubuild.firmware import COMMON_FLAGS, GENERATED_FLAGS
    src = tmp_path / "generated_like.c"
    src.write_text("#include <math.h>\nfloat f(float x) { return x * sin(x) + sqrt(x); }\n")

    def compile_with(flags):
        return subprocess.run(["arm-none-eabi-gcc", "-c", *flags, f"-I{firmware_sources_dir()}", str(src),
                               "-o", str(tmp_path / "g.o")], capture_output=True, text=True)
    plain = compile_with(COMMON_FLAGS)
    assert plain.returncode != 0 and "double-promotion" in plain.stderr
    mapped = compile_with(GENERATED_FLAGS)
    assert mapped.returncode == 0, mapped.stderr


def test_the_size_report_fits_the_stm32f405(clean_build):
    size = json.loads((clean_build.parent / "size.json").read_text())
    assert 0 < size["flash_bytes"] <= size["flash_total"] == 1024 * 1024
    assert size["static_ram_bytes"] + size["stack_bytes"] <= size["ram_total"] == 128 * 1024
    assert size["stack_bytes"] == 16 * 1024


def test_systick_counts_0_168_ticks_per_instruction_under_icount(tmp_path):
    """2 x 100000 instructions of the loop (plus the two reads around it) -> 33600 ticks."""
    tools_or_skip()
    from cosim.build_paths import firmware_sources_dir
    from cosim.fmubuild.firmware import TARGET
    from cosim.pil.target import TICKS_PER_INSTRUCTION
    elf = tmp_path / "calibration.elf"
    subprocess.run(["arm-none-eabi-gcc", *TARGET, "-O2", "-nostartfiles", "-nostdlib",
                    f"-T{firmware_sources_dir() / 'stm32f4.ld'}", str(HERE / "c" / "systick_calibration.c"),
                    "-o", str(elf)], check=True, capture_output=True)
    folder = tempfile.mkdtemp(prefix="uam-cal-")
    path = str(Path(folder) / "usart1")
    listener = socket.socket(socket.AF_UNIX)
    listener.bind(path)
    listener.listen(1)
    listener.settimeout(20)
    qemu = subprocess.Popen(["qemu-system-arm", "-M", "netduinoplus2", "-nographic", "-monitor", "none",
                             "-nodefaults", "-kernel", str(elf), "-chardev", f"socket,id=u,path={path}",
                             "-serial", "chardev:u", "-icount", "shift=0"], stderr=subprocess.DEVNULL)
    try:
        conn, _ = listener.accept()
        conn.settimeout(20)
        data = b""
        while len(data) < 4:
            data += conn.recv(4)
    finally:
        qemu.kill()
        qemu.wait()
        listener.close()
    ticks = struct.unpack("<I", data[:4])[0]
    instructions = ticks / TICKS_PER_INSTRUCTION
    assert abs(instructions - 200000) <= 10, instructions


def test_the_firmware_digest_follows_the_compilers_version_and_the_flags(tmp_path, monkeypatch):
    """As the FMUs' (tests/test_build_platforms.py): another arm-none-eabi-gcc version, or other
    compile or link flags, and the ELF is out of date; the same inputs, the same digest."""
    import os
    tools_or_skip()
    from cosim.fmubuild import firmware
    before = firmware.inputs_digest()
    assert firmware.inputs_digest() == before
    fake = tmp_path / "bin" / firmware.COMPILER
    fake.parent.mkdir()
    fake.write_text("#!/bin/sh\necho 'arm-none-eabi-gcc (upgraded) 99.1'\n")
    fake.chmod(0o755)
    with monkeypatch.context() as m:
        m.setenv("PATH", f"{fake.parent}{os.pathsep}{os.environ['PATH']}")
        assert firmware.inputs_digest() != before, "another compiler version"
    for flags in ("OWN_FLAGS", "GENERATED_FLAGS", "LINK_FLAGS"):
        with monkeypatch.context() as m:
            m.setattr(firmware, flags, getattr(firmware, flags) + ["-DUAM_COSIM_FLAG_CHANGED"])
            assert firmware.inputs_digest() != before, flags
    assert firmware.inputs_digest() == before
