"""No code path evaluates user text: every eval/exec/compile/from_string/new Function in
the server and the front end's source is on this allow-list, with the reason it is safe."""

from __future__ import annotations

import re
from fnmatch import fnmatch
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
SOURCES = [(ROOT / "shapebreeder", ("*.py",)), (ROOT / "web" / "src", ("*.ts", "*.js", "*.mjs"))]
# Built bundles (shapebreeder/static) are third-party code minified; their source is web/src.
SKIP = [ROOT / "shapebreeder" / "static"]

DANGEROUS = re.compile(r"(?<![\w$])(?:eval|exec|compile|from_string)\s*\(|\bnew\s+Function\s*\(|\b__import__\s*\(")

# (files, as a glob relative to ROOT; pattern of the allowed use; why it is safe)
ALLOWED = [
    ("shapebreeder/**.py", r"\bre\.compile\(", "compiles a regular expression, not code"),
    ("web/src/**.ts", r"(?:/|\b[A-Za-z_]\w*)\.exec\(", "RegExp.prototype.exec: the browser has no other exec"),
    ("web/src/rendering/grid.ts", r"\brenderer\.compile\(", "three.js compiles GPU programs from GLSL the server generated from a validated tree"),
    ("web/src/rendering/grid.ts", r"compile\(\) does not reach", "a comment"),
]


def _uses():
    for root, patterns in SOURCES:
        for pattern in patterns:
            for path in sorted(root.rglob(pattern)):
                if any(skip in path.parents for skip in SKIP):
                    continue
                for number, line in enumerate(path.read_text(errors="replace").splitlines(), start=1):
                    if DANGEROUS.search(line):
                        yield path.relative_to(ROOT).as_posix(), number, line.strip()


def _allowed(file: str, line: str) -> bool:
    return any(fnmatch(file, f) and re.search(p, line) for f, p, _ in ALLOWED)


def test_no_eval_outside_the_allow_list():
    offending = [f"{file}:{number}: {line}" for file, number, line in _uses() if not _allowed(file, line)]
    assert not offending, "evaluating text is not allowed:\n" + "\n".join(offending)


def test_the_scan_finds_what_it_looks_for():
    for line in ("eval(text)", "x = exec (code)", "compile(src, 'f', 'exec')", "gp.PrimitiveTree.from_string(s, pset)",
                 "const f = new Function('a', body)", "__import__('os')"):
        assert DANGEROUS.search(line), line
    for line in ("evaluate(x)", "re.compile_later", "self.exec_count"):
        assert not DANGEROUS.search(line), line


def test_every_allowance_is_still_used():
    uses = list(_uses())
    for file, pattern, reason in ALLOWED:
        assert any(fnmatch(f, file) and re.search(pattern, line) for f, _, line in uses), (file, pattern, reason)
