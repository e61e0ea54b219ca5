"""Mechanical mutants of our own C: one operator changed at one place.

Operators (the classic ones, as PIT and mull name them):
  ror   a comparison moved across its boundary (< and <=, > and >=) or negated (< and >=, ...),
        == and != swapped
  aor   binary + and -, * and /, += and -= swapped
  lcr   && and || swapped
  not   a logical ! removed
  cst   an integer constant off by one (n+1, and n-1 when n > 0)
  ret   an early return removed (a return in a nested block, or the body of an unbraced if/else)

Comments, strings, character constants and preprocessor lines (#include, #define, #if, ...)
are never mutated; neither are array sizes in declarations, _Static_assert, nor anything on a
line marked `/* mutation: skip */`. Each mutant is named by file, line, column (both from 1),
the original text and its replacement, so a report and equivalent.toml can name it."""
from dataclasses import dataclass
import re

KEYWORDS = {"auto", "break", "case", "char", "const", "continue", "default", "do", "double", "else", "enum",
            "extern", "float", "for", "goto", "if", "inline", "int", "long", "register", "restrict", "return",
            "short", "signed", "sizeof", "static", "struct", "switch", "typedef", "union", "unsigned", "void",
            "volatile", "while", "_Bool", "_Static_assert"}
TYPE_WORDS = {"char", "const", "double", "float", "int", "long", "short", "signed", "unsigned", "void", "struct",
              "volatile", "restrict", "static", "enum", "union", "_Bool"}
ROR = {"<": ["<=", ">="], "<=": ["<", ">"], ">": [">=", "<="], ">=": [">", "<"], "==": ["!="], "!=": ["=="]}
AOR = {"+": ["-"], "-": ["+"], "*": ["/"], "/": ["*"], "+=": ["-="], "-=": ["+="]}
LCR = {"&&": ["||"], "||": ["&&"]}
OPERATORS = ("ror", "aor", "lcr", "not", "cst", "ret")
SKIP_MARK = "mutation: skip"

TOKEN = re.compile(r"""
    (?P<num>0[xX][0-9a-fA-F]+[uUlL]*|\d+\.\d*(?:[eE][+-]?\d+)?[fFlL]?|\.\d+(?:[eE][+-]?\d+)?[fFlL]?
           |\d+[eE][+-]?\d+[fFlL]?|\d+[uUlL]*)
  | (?P<id>[A-Za-z_]\w*)
  | (?P<op><<=|>>=|->|\+\+|--|&&|\|\||<=|>=|==|!=|\+=|-=|\*=|/=|%=|&=|\|=|\^=|<<|>>|[-+*/%<>=!~&|^?:;,.(){}\[\]])
""", re.VERBOSE)


@dataclass(frozen=True)
class Mutant:
    file: str
    line: int          # from 1
    column: int        # from 1, where `original` starts
    offset: int        # in the file's text
    original: str
    replacement: str
    operator: str
    code: str          # the line as written (stripped), to name the mutant in reports

    @property
    def ident(self):
        return f"{self.file}:{self.line}:{self.column} {self.original!r} -> {self.replacement!r}"

    def apply(self, text):
        if text[self.offset:self.offset + len(self.original)] != self.original:
            raise ValueError(f"{self.ident}: the text at the mutant's place has changed")
        return text[:self.offset] + self.replacement + text[self.offset + len(self.original):]


@dataclass
class Token:
    kind: str
    text: str
    start: int


def code_spans(text):
    """Mask of text: the same length, with comments, strings, character constants and
    preprocessor lines replaced by spaces (newlines kept), so offsets stay the file's."""
    out, i, n = list(text), 0, len(text)
    line_start = True
    while i < n:
        c = text[i]
        if line_start and text[i:i + 200].lstrip(" \t").startswith("#"):
            j = i
            while j < n:                     # a directive runs to an unescaped newline
                if text[j] == "\n" and text[j - 1] != "\\":
                    break
                j += 1
            _blank(out, i, j)
            i = j
            continue
        if text.startswith("/*", i):
            j = text.find("*/", i + 2)
            j = n if j < 0 else j + 2
            _blank(out, i, j)
            i = j
            line_start = False
            continue
        if text.startswith("//", i):
            j = text.find("\n", i)
            j = n if j < 0 else j
            _blank(out, i, j)
            i = j
            continue
        if c in "\"'":
            j = i + 1
            while j < n and text[j] != c:
                j += 2 if text[j] == "\\" else 1
            _blank(out, i, j + 1)
            i = j + 1
            line_start = False
            continue
        line_start = c == "\n" or (line_start and c in " \t")
        i += 1
    return "".join(out)


def _blank(out, start, end):
    for k in range(start, min(end, len(out))):
        if out[k] != "\n":
            out[k] = " "


def tokens(masked):
    return [Token(m.lastgroup, m.group(), m.start()) for m in TOKEN.finditer(masked)]


def _operand_end(tok):
    """True when tok can end an operand, so that an operator after it is binary."""
    return tok is not None and (tok.kind == "num" or (tok.kind == "id" and tok.text not in KEYWORDS)
                                or tok.text in (")", "]"))


def _declaration_star(toks, k):
    """A * that declares a pointer: after a type word, a *_t type, or a capitalised type name
    followed by an identifier (`ModelInstance *inst`)."""
    prev = toks[k - 1] if k else None
    if prev is None or prev.kind != "id":
        return False
    if prev.text in TYPE_WORDS or prev.text.endswith("_t"):
        return True
    before = toks[k - 2] if k > 1 else None
    after = toks[k + 1] if k + 1 < len(toks) else None
    starts_statement = before is None or before.text in (";", "{", "}", "(", ",", "const", "static")
    return starts_statement and after is not None and after.kind == "id" and prev.text[:1].isupper()


def _array_size(toks, k):
    """Inside the [] of a declaration: `type name[...]` (an index in an expression is not)."""
    depth, j = 0, k - 1
    while j >= 0:
        t = toks[j].text
        if t == "]":
            depth += 1
        elif t == "[":
            if depth == 0:
                break
            depth -= 1
        elif t in (";", "{", "}") and depth == 0:
            return False
        j -= 1
    if j < 2 or toks[j - 1].kind != "id":
        return False
    before = toks[j - 2]
    return before.kind == "id" and (before.text in TYPE_WORDS or before.text.endswith("_t")
                                    or before.text[:1].isupper()) or before.text == "*"


def _int_value(text):
    body = text.rstrip("uUlL")
    return int(body, 16) if body[:2].lower() == "0x" else int(body, 10), body, text[len(body):]


def _early_returns(toks, masked):
    """(start, end) of each `return ...;` that is not its function's last statement at the top
    level: in a nested block, or the body of an unbraced if/else."""
    out, depth = [], 0
    for k, t in enumerate(toks):
        if t.text == "{":
            depth += 1
        elif t.text == "}":
            depth -= 1
        elif t.text == "return":
            end = k
            while end < len(toks) and toks[end].text != ";":
                end += 1
            if end == len(toks):
                continue
            prev = toks[k - 1] if k else None
            unbraced = prev is not None and (prev.text == "else" or (prev.text == ")" and _closes_if(toks, k - 1)))
            if depth >= 2 or unbraced:
                out.append((t.start, toks[end].start + 1))
    return out


def _closes_if(toks, k):
    """toks[k] is a ) closing the condition of an if/while/for."""
    depth, j = 0, k
    while j >= 0:
        if toks[j].text == ")":
            depth += 1
        elif toks[j].text == "(":
            depth -= 1
            if depth == 0:
                return j > 0 and toks[j - 1].text in ("if", "while", "for")
        j -= 1
    return False


def _skipped_lines(text):
    lines = text.split("\n")
    return {k + 1 for k, line in enumerate(lines) if SKIP_MARK in line or "_Static_assert" in line}


def mutants(text, file, operators=OPERATORS):
    """Every mutant of the C source text, in file order."""
    masked = code_spans(text)
    toks = tokens(masked)
    line_starts = [0] + [m.end() for m in re.finditer("\n", text)]
    lines = text.split("\n")
    skipped = _skipped_lines(text)
    found = []

    def add(offset, original, replacement, operator):
        import bisect
        line = bisect.bisect_right(line_starts, offset)
        if line in skipped:
            return
        found.append(Mutant(file, line, offset - line_starts[line - 1] + 1, offset, original, replacement,
                            operator, lines[line - 1].strip()))

    for k, t in enumerate(toks):
        prev = toks[k - 1] if k else None
        if t.kind == "op":
            if "ror" in operators and t.text in ROR:
                for r in ROR[t.text]:
                    add(t.start, t.text, r, "ror")
            elif "aor" in operators and t.text in AOR and not _array_size(toks, k):
                binary = t.text.endswith("=") or (_operand_end(prev) and not
                                                  (t.text == "*" and _declaration_star(toks, k)))
                if binary:
                    for r in AOR[t.text]:
                        add(t.start, t.text, r, "aor")
            elif "lcr" in operators and t.text in LCR:
                for r in LCR[t.text]:
                    add(t.start, t.text, r, "lcr")
            elif "not" in operators and t.text == "!":
                add(t.start, "!", "", "not")
        elif t.kind == "num" and "cst" in operators and re.fullmatch(r"0[xX][0-9a-fA-F]+[uUlL]*|\d+[uUlL]*", t.text):
            if not _array_size(toks, k):
                value, body, suffix = _int_value(t.text)
                hexa = body[:2].lower() == "0x"
                for v in (value + 1, value - 1):
                    if v >= 0:
                        add(t.start, t.text, (f"0x{v:X}" if hexa else str(v)) + suffix, "cst")
    if "ret" in operators:
        for start, end in _early_returns(toks, masked):
            add(start, text[start:end], "(void)0;", "ret")
    found.sort(key=lambda m: (m.offset, m.operator, m.replacement))
    return found
