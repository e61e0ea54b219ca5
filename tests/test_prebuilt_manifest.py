"""Which prebuilt FMU or host library cosim/prebuilt.py hands out: only files of this version,
inside the prebuilt folder, named by a manifest of the shape build_wheel writes; a stale,
tampered or corrupt one is None (then the FMU is built, or one line says what to install)."""
import json
import zipfile

import pytest

from cosim import __version__
from cosim.prebuilt import MANIFEST_NAME, host_folder, manifest, prebuilt_fmu, prebuilt_library, sources_hash


def fmu_of(path, version):
    """A minimal FMU whose description says which uam-cosim version generated it."""
    with zipfile.ZipFile(path, "w") as z:
        z.writestr("modelDescription.xml", f'<fmiModelDescription generationTool="uam-cosim {version} (test)"/>')
    return path


def write_manifest(folder, content):
    (folder / MANIFEST_NAME).write_text(content if isinstance(content, str) else json.dumps(content))


def test_a_prebuilt_fmu_of_this_version_is_used(tmp_path):
    fmu_of(tmp_path / "plant.fmu", __version__)
    write_manifest(tmp_path, {"version": __version__, "fmus": {"plant": "plant.fmu"}})
    assert prebuilt_fmu("plant", tmp_path) == tmp_path / "plant.fmu"


def test_a_prebuilt_fmu_of_another_version_is_not_used_under_this_version_s_manifest(tmp_path):
    fmu_of(tmp_path / "plant.fmu", "0.0.0-other")
    write_manifest(tmp_path, {"version": __version__, "fmus": {"plant": "plant.fmu"}})
    assert prebuilt_fmu("plant", tmp_path) is None


@pytest.mark.parametrize("content", ["[1, 2]", '"text"', "null",
                                     {"version": __version__, "fmus": ["plant"]},
                                     {"version": __version__, "fmus": {"plant": 7}},
                                     {"version": __version__, "libraries": ["codec"]}])
def test_a_corrupt_manifest_hands_out_nothing_and_raises_nothing(tmp_path, content):
    fmu_of(tmp_path / "plant.fmu", __version__)
    write_manifest(tmp_path, content)
    assert prebuilt_fmu("plant", tmp_path) is None
    assert prebuilt_library("codec", [], tmp_path) is None
    if not isinstance(content, dict) or not isinstance(content.get("fmus", {}), dict) \
            or not isinstance(content.get("libraries", {}), dict):
        assert manifest(tmp_path) is None


def test_a_manifest_entry_outside_the_prebuilt_folder_is_not_used(tmp_path):
    folder = tmp_path / "_prebuilt"
    folder.mkdir()
    fmu_of(tmp_path / "elsewhere.fmu", __version__)
    (tmp_path / "libcodec.so").write_bytes(b"not ours")
    source = tmp_path / "codec.c"
    source.write_text("int f(void) { return 1; }\n")
    write_manifest(folder, {"version": __version__, "fmus": {"plant": "../elsewhere.fmu"},
                            "libraries": {"codec": {"sources": sources_hash([source]),
                                                    "files": {host_folder(): "../libcodec.so"}}}})
    assert prebuilt_fmu("plant", folder) is None
    assert prebuilt_library("codec", [source], folder) is None


def test_a_library_compiled_from_other_sources_is_not_used(tmp_path):
    source = tmp_path / "codec.c"
    source.write_text("int f(void) { return 1; }\n")
    (tmp_path / "libcodec.so").write_bytes(b"\x7fELF")
    entry = {"sources": sources_hash([source]), "files": {host_folder(): "libcodec.so"}}
    write_manifest(tmp_path, {"version": __version__, "libraries": {"codec": entry}})
    assert prebuilt_library("codec", [source], tmp_path) == tmp_path / "libcodec.so"
    source.write_text("int f(void) { return 2; }\n")
    assert prebuilt_library("codec", [source], tmp_path) is None
