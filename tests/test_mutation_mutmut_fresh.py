"""tools/mutation/mutmut_fresh.py, which runs mutmut's survivors again from a fresh interpreter:
it finds the file a mutant's name points to, runs the covering test files quickest first (as the
selection lists them), reads mutmut's survivors, and always puts the source back."""
from pathlib import Path
import subprocess
import sys

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tools" / "mutation"))

import mutmut_fresh  # noqa: E402


def test_a_mutants_name_gives_its_source_file():
    assert mutmut_fresh.source_file("cosim.loop.link.xǁChannelǁcarry__mutmut_3") == Path("cosim/loop/link.py")
    assert mutmut_fresh.source_file("cosim.time_grid.x_ticks__mutmut_7") == Path("cosim/time_grid.py")
    assert mutmut_fresh.source_file("cosim.xyz.x_f__mutmut_1") == Path("cosim/xyz.py")


def _fake_mutmut(monkeypatch, outputs, applied=None):
    def run(cmd, cwd=None, **kwargs):
        verb = cmd[3]
        if verb == "apply" and applied:
            applied(Path(cwd))
        return subprocess.CompletedProcess(cmd, 0, stdout=outputs.get(verb, ""), stderr="")
    monkeypatch.setattr(mutmut_fresh.subprocess, "run", run)


def test_covering_files_run_in_the_selections_order_and_survivors_are_read(tmp_path, monkeypatch):
    (tmp_path / "pyproject.toml").write_text(
        '[tool.mutmut]\npytest_add_cli_args_test_selection = ["tests/test_b.py", "tests/test_a.py"]\n')
    _fake_mutmut(monkeypatch, {
        "tests-for-mutant": "tests/test_a.py::t1\ntests/test_c.py::t2\ntests/test_b.py::t3[x]\n",
        "results": "    m.x_f__mutmut_1: survived\n    m.x_f__mutmut_2: killed\n    m.x_g__mutmut_1: no tests\n"})
    assert mutmut_fresh.test_files("m.x_f__mutmut_1", tmp_path) == ["tests/test_b.py", "tests/test_a.py",
                                                                     "tests/test_c.py"]
    assert mutmut_fresh.survivors(tmp_path) == ["m.x_f__mutmut_1", "m.x_g__mutmut_1"]
    _fake_mutmut(monkeypatch, {"tests-for-mutant": ""})
    assert mutmut_fresh.test_files("m.x_f__mutmut_1", tmp_path) == ["tests/test_b.py", "tests/test_a.py"]


def test_the_source_is_put_back_whatever_the_tests_do(tmp_path, monkeypatch):
    source = tmp_path / "m.py"
    source.write_text("x = 1\n")
    (tmp_path / "pyproject.toml").write_text('[tool.mutmut]\npytest_add_cli_args_test_selection = []\n')
    _fake_mutmut(monkeypatch, {}, applied=lambda cwd: (cwd / "m.py").write_text("x = 2\n"))

    def tests_time_out(*a, **k):
        raise subprocess.TimeoutExpired("pytest", 1)
    monkeypatch.setattr(mutmut_fresh, "run", tests_time_out)
    status, _, _ = mutmut_fresh.run_one("m.x__mutmut_1", tmp_path, timeout=1)
    assert status == "timeout" and source.read_text() == "x = 1\n"
    _fake_mutmut(monkeypatch, {})                        # mutmut apply that changes nothing
    assert mutmut_fresh.run_one("m.x__mutmut_1", tmp_path, timeout=1)[0] == "not applied"
