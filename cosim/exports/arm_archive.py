"""An FMU for FMI 2.0 importers on aarch64 Linux that look in binaries/linux64.

FMI 2.0 has no folder for ARM Linux: our FMUs keep the x86_64 binary in linux64 and the ARM one
under the FMI 3.0 tuple aarch64-linux. FMPy's Python loader (fmpy.platform is "linux64" on
aarch64 too) and the FMI Library look in linux64 on ARM and find the x86_64 file, which fails
with a misleading "cannot open shared object file: No such file or directory". The ARM-only copy
moves the aarch64 binary to binaries/linux64 and leaves out the others, so that no importer on
any machine can load a binary of the wrong architecture by that name; modelDescription.xml,
sources/, resources/ and documentation/ are copied byte for byte (docs/platforms.md#aarch64-folder)."""
import os
from pathlib import Path
import secrets
import zipfile

ARM_FOLDER = "aarch64-linux"
LOOKED_IN = "linux64"
ELF_MACHINE_AARCH64 = 183       # e_machine of an ELF for ARM 64-bit


class ArmArchiveError(ValueError):
    """The FMU has no aarch64 binary, or the output cannot be written; the message says which."""


def is_aarch64_elf(data):
    """True for the bytes of a little-endian 64-bit ELF built for aarch64."""
    return data[:4] == b"\x7fELF" and data[4] == 2 and data[5] == 1 and \
        int.from_bytes(data[18:20], "little") == ELF_MACHINE_AARCH64


def arm_only_archive(fmu, out):
    """Write the ARM-only copy of `fmu` to `out` (a new file: refused if it exists); its path."""
    fmu, out = Path(fmu), Path(out)
    if out.exists():
        raise ArmArchiveError(f"{out} already exists; remove it or choose another folder")
    with zipfile.ZipFile(fmu) as z:
        arm = [i for i in z.infolist() if i.filename.startswith(f"binaries/{ARM_FOLDER}/") and not i.is_dir()]
        if not arm:
            raise ArmArchiveError(f"{fmu.name} has no binaries/{ARM_FOLDER}/ binary (build it with "
                                  "gcc-aarch64-linux-gnu installed: apt-get install gcc-aarch64-linux-gnu)")
        tmp = out.with_name(f".{out.name}.{os.getpid()}-{secrets.token_hex(4)}.tmp")
        try:
            with open(tmp, "xb") as f, zipfile.ZipFile(f, "w", zipfile.ZIP_DEFLATED) as w:
                for item in z.infolist():
                    if item.filename.startswith("binaries/"):
                        continue
                    w.writestr(item, z.read(item))
                for item in arm:
                    data = z.read(item)
                    if not is_aarch64_elf(data):
                        raise ArmArchiveError(f"{fmu.name}: {item.filename} is not an aarch64 ELF")
                    name = item.filename.replace(f"binaries/{ARM_FOLDER}/", f"binaries/{LOOKED_IN}/", 1)
                    info = zipfile.ZipInfo(name, item.date_time)
                    info.external_attr = item.external_attr
                    w.writestr(info, data, zipfile.ZIP_DEFLATED)
            try:
                os.link(tmp, out)       # fails if a file appeared there meanwhile: not ours to replace
            except FileExistsError:
                raise ArmArchiveError(f"{out} already exists; remove it or choose another folder") from None
        finally:
            tmp.unlink(missing_ok=True)
    return out
