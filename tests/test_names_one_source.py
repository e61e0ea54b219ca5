"""The controller names, the DOF names and the parameter-set names each have one source
(cosim.laws.registry, cosim.columns.Q_NAMES, cosim.parameters.PARAMETER_SETS) that the rest of
the package reads, so adding or renaming one cannot leave a stale copy behind."""
import ast
from pathlib import Path
import re

import pytest

from cosim import cli, columns, parameters, scenario
from cosim.laws import registry

ROOT = Path(__file__).resolve().parents[1]
# A literal list of them: the names side by side, in either order.
COPIES = {
    "cosim/parameters.py": re.compile(r"""["']table1-literal["']"""),
    "cosim/columns.py": re.compile(r"""["']phi["']\s*,\s*["']theta["']"""),
}


def test_no_module_holds_a_copy_of_the_name_lists():
    for path in sorted((ROOT / "cosim").rglob("*.py")):
        rel = path.relative_to(ROOT).as_posix()
        text = path.read_text()
        for source, pattern in COPIES.items():
            if rel != source:
                assert not pattern.search(text), f"{rel} lists names that {source} owns"


def _law_homes(name):
    """Where a law may be named: the registry, its module and its FMU folder."""
    return {"cosim/laws/registry.py", f"cosim/laws/{name}.py"}, f"fmu/{name}/"


def _python_mentions(tree, names):
    """(line, what) for each place the code names a law: a string that is a law's name, a
    variable, argument, attribute or import whose name is one or has one as a word
    (indexes_hinf), a module imported by a law's name."""
    found = []
    words = lambda ident: set(ident.lower().split("_"))   # noqa: E731
    for node in ast.walk(tree):
        if isinstance(node, ast.Constant) and isinstance(node.value, str) and node.value in names:
            found.append((node.lineno, repr(node.value)))
        elif isinstance(node, ast.Name) and words(node.id) & names:
            found.append((node.lineno, node.id))
        elif isinstance(node, ast.arg) and words(node.arg) & names:
            found.append((node.lineno, node.arg))
        elif isinstance(node, ast.Attribute) and words(node.attr) & names:
            found.append((node.lineno, node.attr))
        elif isinstance(node, (ast.Import, ast.ImportFrom)):
            modules = [getattr(node, "module", None) or ""] + [a.name for a in node.names]
            for m in modules:
                if set(m.split(".")) & names:
                    found.append((node.lineno, m))
    return found


def _c_mentions(text, names):
    """(line, token) for each C identifier naming a law (hinf_sample, PIL_LAW_HINF), comments
    and strings left out."""
    code = re.sub(r"/\*.*?\*/|//[^\n]*|\"(\\.|[^\"\\])*\"", lambda m: re.sub(r"[^\n]", " ", m.group()), text,
                  flags=re.S)
    found = []
    for m in re.finditer(r"\b\w+\b", code):
        if set(m.group().lower().split("_")) & names:
            found.append((code.count("\n", 0, m.start()) + 1, m.group()))
    return found


def law_mentions(root, names):
    """Every place outside a law's homes, in the package, the benchmarks, the firmware and the
    FMUs' shared C, that names one of `names`: [(file, line, what)]."""
    names = set(names)
    files = [*(root / "cosim").rglob("*.py"), *(root / "benchmarks").glob("*.py"), root / "build.py",
             *(root / "firmware").glob("*.[ch]"), *(root / "fmu").rglob("*.py"), *(root / "fmu").rglob("*.[ch]"),
             *(root / "cosim").rglob("*.[ch]")]
    out = []
    for path in sorted(set(f for f in files if f.is_file())):
        rel = path.relative_to(root).as_posix()
        if "/_c_sources/" in rel or "/_firmware_sources/" in rel:   # copies made by packaging
            continue
        found = (_python_mentions(ast.parse(path.read_text()), names) if path.suffix == ".py"
                 else _c_mentions(path.read_text(), names))
        for line, what in found:
            homes = [n for n in names if what.lower() == n or n in what.lower().split("_") or n in what.split(".")
                     or f"'{n}'" == what or f'"{n}"' == what]
            if not any(rel in _law_homes(n)[0] or rel.startswith(_law_homes(n)[1]) for n in homes):
                out.append((rel, line, what))
    return out


def test_no_law_is_named_outside_the_registry_and_its_own_files():
    mentions = law_mentions(ROOT, registry.NAMES)
    assert not mentions, "laws named outside cosim/laws/registry.py and their own files:\n" + "\n".join(
        f"{f}:{line}: {what}" for f, line, what in mentions)


@pytest.mark.parametrize("snippet, expected", [
    ('LAWS = {"hinf": 1, "winf": 2}\n', ["'hinf'", "'winf'"]),
    ("def table2(indexes_hinf, indexes_winf):\n    pass\n", ["indexes_hinf", "indexes_winf"]),
    ("from cosim import hinf\nx = hinf.TUNING\n", ["hinf", "hinf"]),
    ("from .tuning.winf import DEFAULT_TUNING\n", ["tuning.winf"]),
])
def test_the_guard_sees_each_way_of_naming_a_law(tmp_path, snippet, expected):
    (tmp_path / "cosim").mkdir()
    (tmp_path / "cosim" / "consumer.py").write_text(snippet)
    found = [what for _, _, what in law_mentions(tmp_path, ("hinf", "winf"))]
    assert sorted(found) == sorted(expected)


def test_the_guard_sees_a_law_in_c_but_not_in_its_comments(tmp_path):
    (tmp_path / "firmware").mkdir()
    (tmp_path / "firmware" / "main.c").write_text(
        "/* hinf and winf */\nstatic const int x[] = {PIL_LAW_HINF, 2}; // winf\nconst char *s = \"winf\";\n")
    assert [(line, what) for _, line, what in law_mentions(tmp_path, ("hinf", "winf"))] == [(2, "PIL_LAW_HINF")]


def _option(command, option):
    sub = next(a for a in cli.parser()._actions if a.dest == "command").choices[command]
    return next(a for a in sub._actions if option in a.option_strings)


def _choices(command, option):
    return _option(command, option).choices


def test_the_command_line_offers_the_sources_names():
    assert tuple(_choices("export-ssp", "--controller")) == registry.NAMES
    run = _option("run", "--controller")     # a type: a registered name, or the user's own FMU
    assert [run.type(c) for c in registry.NAMES] == list(registry.NAMES)
    assert run.metavar == "{%s,PATH.fmu}" % ",".join(registry.NAMES)
    from cosim.pil.session import TARGETS
    assert _option("run", "--target").metavar == "|".join(TARGETS) == _option("compare", "--target").metavar
    stability = _option("stability", "--controllers")     # the laws by name, comma-separated as compare's
    assert stability.type(",".join(registry.NAMES)) == list(registry.NAMES)
    assert tuple(_choices("stability", "--parameter-set")) == tuple(parameters.PARAMETER_SETS)


def test_scenario_reads_the_dof_names_from_the_columns():
    assert tuple(scenario.Q_NAMES) == tuple(columns.Q_NAMES)


def test_the_frame_flag_is_written_only_in_the_codec_header():
    """0x7E opens and closes every frame, in the master, the PIL host and the firmware alike:
    cosim/link_codec.h defines it (LINK_FLAG), cosim/loop/link.py reads it from there."""
    import io
    import tokenize
    found = []
    for path in sorted([*(ROOT / "cosim").rglob("*.py"), *(ROOT / "benchmarks").glob("*.py")]):
        for tok in tokenize.generate_tokens(io.StringIO(path.read_text()).readline):
            if tok.type == tokenize.NUMBER and tok.string.lower() == "0x7e":
                found.append(f"{path.relative_to(ROOT)}:{tok.start[0]}")
    for path in sorted([*(ROOT / "firmware").glob("*.[ch]"), *(ROOT / "cosim").glob("*.[ch]"),
                        *(ROOT / "fmu").rglob("*.[ch]")]):
        if path.name == "link_codec.h":
            continue
        code = re.sub(r"/\*.*?\*/|//[^\n]*", "", path.read_text(), flags=re.S)
        found += [f"{path.relative_to(ROOT)}" for _ in re.finditer(r"\b0x7[eE]\b", code)]
    assert not found, found
    from cosim.loop import link
    assert link.FLAG == 0x7E and link.encode_frame(1, [0.0])[0] == link.FLAG == link.encode_frame(1, [0.0])[-1]


def test_the_target_kinds_are_spelled_in_their_table_alone():
    """host, qemu and serial:PORT are TARGET_KINDS' entries (cosim/pil/session.py): no other
    module compares a --target's text with a kind's name; they ask the parsed Target."""
    import re
    from cosim.pil.session import TARGET_KINDS, parse_target
    root = Path(__file__).resolve().parents[1] / "cosim"
    kinds = "|".join(TARGET_KINDS)
    branch = re.compile(rf"""target\S*\s*(==|!=|\bin\b|\bnot in\b)\s*[(\[]?[^)\n]*["']({kinds})""")
    found = [f"{p.relative_to(root)}:{n}" for p in sorted(root.rglob("*.py")) if p.name != "session.py"
             for n, line in enumerate(p.read_text().splitlines(), 1) if branch.search(line)]
    assert found == []
    assert [str(parse_target(t)) for t in ("host", None, "qemu", "serial:/dev/ttyS0")] == \
        ["host", "host", "qemu", "serial:/dev/ttyS0"]
    assert [parse_target(t).board for t in ("host", "qemu", "serial:COM3")] == [False, True, True]


def test_the_papers_baud_rate_is_written_once():
    """115200 baud is PAPER_BAUD (cosim/loop/link.py): the links' default, the firmware's USART
    (PIL_BAUD in the pil_protocol.h the build writes), the serial board's port and the
    messages read it; no other source file of ours writes the number."""
    from cosim.loop.link import PAPER_BAUD, LinkSettings
    from cosim.pil import protocol
    from cosim.pil.transport import SerialTransport
    import inspect
    root = Path(__file__).resolve().parents[1]
    files = [p for d in ("cosim", "firmware", "fmu") for p in (root / d).rglob("*")
             if p.suffix in (".py", ".c", ".h") and "__pycache__" not in p.parts]
    written = [str(p.relative_to(root)) for p in files if str(PAPER_BAUD) in p.read_text()]
    assert written == ["cosim/loop/link.py"]
    assert f"#define PIL_BAUD {PAPER_BAUD}u" in protocol.c_header()
    assert "PIL_BAUD" in (root / "firmware" / "usart.c").read_text()
    assert LinkSettings().baud == PAPER_BAUD
    assert inspect.signature(SerialTransport).parameters["baud"].default == PAPER_BAUD


def test_the_communication_step_is_the_plants_own():
    """The master's step is the plant FMU's h_int (run_loop reads it from the instance; the
    analyses, the SSP export and the progress bar from the plant's definition): no module of
    ours writes the millisecond as a step, and both readings agree."""
    import re
    from fmpy import read_model_description
    from cosim.artifacts import fmu_paths
    from cosim.scenario import communication_step
    root = Path(__file__).resolve().parents[1] / "cosim"
    step = re.compile(r"(\bh\s*=\s*|\bTICK\s*=\s*|STEP\s*=\s*|/\s*)(1e-3|0\.001)\b")
    found = [f"{p.relative_to(root)}:{n}" for p in sorted(root.rglob("*.py"))
             for n, line in enumerate(p.read_text().splitlines(), 1) if step.search(line)]
    assert found == []
    md = read_model_description(str(fmu_paths(names=["plant"])["plant"]))
    (h_int,) = [float(v.start) for v in md.modelVariables if v.name == "h_int"]
    assert h_int == communication_step() == 1e-3
