"""call_replay.c (the cross-check's win64 replay, cosim/exports/crosscheck_replay.py) compiled
for the host with ASan and UBSan and run on the plant's linux64 binary: a well-formed script
prints what fmi2GetReal returned, and a malformed one (missing or extra arguments, a second
instantiate) is refused with exit 1 rather than replayed as something else."""
import subprocess
import zipfile
from pathlib import Path

import fmpy
import pytest

from cosim.exports.crosscheck_replay import REPLAY_SOURCE


@pytest.fixture(scope="module")
def replay(fmus, tmp_path_factory):
    """(the replay program, the script's header lines for the unzipped plant, the value
    reference of its output q[1])."""
    work = tmp_path_factory.mktemp("replay")
    with zipfile.ZipFile(fmus["plant"]) as z:
        z.extractall(work / "plant")
    md = fmpy.read_model_description(str(work / "plant"))
    exe = work / "call_replay"
    subprocess.run(["gcc", "-O1", "-g", "-std=c99", "-Wall", "-Wextra", "-Werror", "-fsanitize=address,undefined",
                    "-fno-sanitize-recover=all", f"-I{Path(fmpy.__file__).parent / 'c-code'}", str(REPLAY_SOURCE),
                    "-o", str(exe), "-ldl"], check=True)
    head = [f"library {work / 'plant' / 'binaries' / 'linux64' / 'plant.so'}", "instance replay",
            f"guid {md.guid}", f"resources file://{work / 'plant' / 'resources'}"]
    vr = next(v.valueReference for v in md.modelVariables if v.name == "q[1]")
    return exe, head, vr


def run(replay, tmp_path, lines):
    exe, head, _ = replay
    script = tmp_path / "calls.txt"
    script.write_text("\n".join([*head, *lines]) + "\n")
    return subprocess.run([str(exe), str(script)], capture_output=True, text=True, timeout=60)


def flight(vr):
    return ["instantiate", "setup 0 0.0 0.0 0 1.0", "enter", "exit", f"get 1 {vr}", "step 0.0 0.001",
            f"get 1 {vr}", "terminate"]


def test_a_well_formed_script_prints_each_get_then_the_end_mark(replay, tmp_path):
    proc = run(replay, tmp_path, flight(replay[2]))
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    assert len(lines) == 3 and lines[2] == "#"
    assert all(len(line.split()) == 1 for line in lines[:2])


@pytest.mark.parametrize("bad, why", [
    ("get", "a count, then exactly that many"),                 # no count: was a get of nothing, exit 0
    ("get abc", "a count, then exactly that many"),
    ("get 1 {vr} 99", "a count, then exactly that many"),       # one more than the count: was dropped
    ("set 1 {vr}", "a count, then exactly that many"),
    ("step 0.0 0.001 0.002", "two numbers expected"),           # was stepped, the third ignored
    ("setup 0 0.0 0.0 0 1.0 7", "five numbers expected"),
    ("terminate now", "takes no argument"),
    ("instantiate", "an instance already exists"),              # was a second instance, the first leaked
])
def test_a_malformed_line_is_refused_with_exit_1(replay, tmp_path, bad, why):
    lines = flight(replay[2])
    lines.insert(4, bad.format(vr=replay[2]))
    proc = run(replay, tmp_path, lines)
    assert proc.returncode == 1, (proc.stdout, proc.stderr)
    assert why in proc.stderr
