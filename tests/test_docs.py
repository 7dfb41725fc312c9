"""Every python snippet of README.md and docs/ runs, and prints what its comments claim.

The blocks of one page run in order, in one namespace (a page may build on its earlier blocks), in a
temporary folder in which ``tests`` links to the repository's ``tests/`` (the data files snippets
read), so whatever a snippet writes (``out/e2.html``) stays out of the checkout.

Claimed output: a comment ``# [prose] -> CLAIM`` at the end of a ``print(...)`` call or of a bare
expression is checked against what the call prints (or what ``print`` would print of the value):

- ``-> > 0``, ``-> >= 1e-3``, ``-> < 5``, ``-> <= 2``: the printed number (the value) is within the bound;
- any other CLAIM is the text printed: ``...`` stands for any text, runs of spaces for any spaces,
  and every number claimed must be printed to within half a unit of its last digit (``0.185``
  admits [0.1845, 0.1855], ``52`` only 52).

A block whose first line is ``# examples/<path>.py`` shows that file: it must equal the file, and
instead of running the text, the page imports the file (``examples.<path>``) into its namespace, so
that a file and its page can neither drift apart nor register a shape twice.

A comment on such a line that states a number without the arrow (``# > 0``, ``# 52 shapes``) fails
``test_claims_use_the_arrow``, so a new claim cannot go unchecked.
"""

from __future__ import annotations

import ast
import importlib
import io
import operator
import re
import tokenize
from pathlib import Path

import matplotlib
import pytest

ROOT = Path(__file__).resolve().parent.parent
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]
BLOCK = re.compile(r"^```python\n(.*?)^```", re.S | re.M)
ARROW = re.compile(r"(?:^|\s)->\s+(.*?)\s*$")
BOUND = re.compile(r"(>=|<=|>|<)\s*(\S+)\s*$")
NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
PIECE = re.compile(rf"(\.\.\.)|({NUMBER})|(\s+)|(.)", re.S)
FILE = re.compile(r"# (examples/[\w/]+)\.py\n")
COMPARE = {">": operator.gt, ">=": operator.ge, "<": operator.lt, "<=": operator.le}
UNCHECKED = re.compile(r"#\s*(?:[<>]=?\s*[-+]?\.?\d|[-+]?\d)")


class ClaimError(AssertionError):
    """A snippet printed other than its comment claims."""


def blocks(page: Path) -> list[str]:
    return BLOCK.findall(page.read_text())


def comments(code: str) -> dict[int, str]:
    """The comment ending each line of code (1-based line -> text after '#')."""
    tokens = tokenize.generate_tokens(io.StringIO(code).readline)
    return {t.start[0]: t.string for t in tokens if t.type == tokenize.COMMENT}


def expression_lines(tree: ast.Module) -> dict[int, ast.Expr]:
    """The statements that are expressions (a print call, a value), by their last line."""
    return {node.end_lineno: node for node in ast.walk(tree) if isinstance(node, ast.Expr)}


def claim_of(comment: str) -> str | None:
    m = ARROW.search(comment.lstrip("#"))
    return m.group(1) if m else None


def half_unit(text: str) -> float:
    """Half a unit of the last digit of a number as written: '0.185' -> 5e-4, '52' -> 0.5, '2e-3' -> 5e-4."""
    mantissa, _, exponent = text.lower().partition("e")
    decimals = len(mantissa.partition(".")[2])
    return 0.5 * 10.0 ** (int(exponent or 0) - decimals)


def matches(claim: str, printed: str) -> bool:
    """Whether printed text satisfies a claim (the rules in this module's docstring)."""
    bound = BOUND.fullmatch(claim)
    if bound:
        return COMPARE[bound.group(1)](float(printed), float(bound.group(2)))
    pattern, expected = [], []
    for dots, number, space, char in PIECE.findall(claim):
        if dots:
            pattern.append(".*?")
        elif number:
            pattern.append(f"({NUMBER})")
            expected.append(number)
        elif space:
            pattern.append(r"\s+")
        else:
            pattern.append(re.escape(char))
    m = re.fullmatch("".join(pattern), printed.strip(), re.S)
    return m is not None and all(abs(float(got) - float(want)) <= half_unit(want) * (1 + 1e-9)
                                 for got, want in zip(m.groups(), expected, strict=True))


class Claims(ast.NodeTransformer):
    """Rewrites each claimed expression statement into a call of ``__claim__(line, ...)``: a print
    call keeps its arguments (``__claim__`` prints them and checks the text), a value is passed whole."""

    def __init__(self, lines: dict[int, str]):
        self.lines = lines

    def visit_Expr(self, node: ast.Expr) -> ast.Expr:
        if node.end_lineno not in self.lines:
            return node
        call = node.value
        printing = isinstance(call, ast.Call) and isinstance(call.func, ast.Name) and call.func.id == "print"
        args = [*call.args] if printing else [call]
        keywords = call.keywords if printing else []
        line = ast.Constant(node.end_lineno)
        new = ast.Call(ast.Name("__claim__", ast.Load()), [line, ast.Constant(printing), *args], keywords)
        return ast.copy_location(ast.Expr(ast.copy_location(new, node)), node)


def checker(where: str, lines: dict[int, str]):
    def __claim__(line: int, printing: bool, *args, **kw) -> None:
        if printing:
            buffer = io.StringIO()
            print(*args, **kw, file=buffer)
            text = buffer.getvalue()
            print(text, end="")
        else:
            text = str(args[0])
        if not matches(lines[line], text):
            raise ClaimError(f"{where}, line {line}: claims {lines[line]!r}, printed {text!r}")
    return __claim__


def compiled(code: str, where: str):
    """The block compiled with its claims checked, and the checker to put in its namespace."""
    tree = ast.parse(code)
    statements = expression_lines(tree)
    lines = {n: claim for n, text in comments(code).items() if (claim := claim_of(text)) is not None}
    for n in lines:
        assert n in statements, f"{where}, line {n}: a '-> claim' must end a print call or an expression"
    tree = ast.fix_missing_locations(Claims(lines).visit(tree))
    return compile(tree, where, "exec"), checker(where, lines)


@pytest.mark.parametrize("page", [p for p in PAGES if blocks(p)], ids=lambda p: str(p.relative_to(ROOT)))
def test_snippets_run(page, monkeypatch, tmp_path):
    matplotlib.use("Agg")
    (tmp_path / "tests").symlink_to(ROOT / "tests")
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("ROS_PACKAGE_PATH", "")  # a page sets it for placo's meshes: restored after the page
    monkeypatch.delenv("ROS_PACKAGE_PATH")
    namespace: dict = {"__name__": "__docs__"}
    for k, code in enumerate(blocks(page)):
        where = f"{page.relative_to(ROOT)}, python block {k}"
        shown = FILE.match(code)
        if shown:
            path = ROOT / f"{shown.group(1)}.py"
            assert code[shown.end():] == path.read_text(), f"{where} differs from {path.relative_to(ROOT)}"
            namespace.update(vars(importlib.import_module(shown.group(1).replace("/", "."))))
            continue
        program, namespace["__claim__"] = compiled(code, where)
        try:
            exec(program, namespace)
        except ClaimError:
            raise
        except Exception as exc:
            raise AssertionError(f"{where} failed: {exc!r}\n{code}") from exc


def test_claims_use_the_arrow():
    """A number stated in the comment of a print call or an expression is written as a claim."""
    bare = []
    for page in PAGES:
        for k, code in enumerate(blocks(page)):
            statements = expression_lines(ast.parse(code))
            bare += [f"{page.relative_to(ROOT)}[{k}] line {n}: {text}" for n, text in comments(code).items()
                     if n in statements and claim_of(text) is None and UNCHECKED.match(text)]
    assert not bare, "write these as '# prose -> claim' (tests/test_docs.py):\n" + "\n".join(bare)


@pytest.mark.parametrize("claim, printed, ok", [
    ("0.185", "0.1853", True), ("0.185", "0.1856", False),
    ("52 shapes drawn, skipped: []", "52 shapes drawn, skipped: []", True),
    ("52 shapes", "53 shapes", False), ("> 0", "0.01", True), ("> 0", "-0.01", False), ("<= 2", "2.0", True),
    ("('proxqp', 'daqp', ...)", "('proxqp', 'daqp', 'osqp')", True), ("('proxqp', ...)", "('daqp',)", False),
    ("Robot('x', nq=9, ...)", "Robot('x', nq=9, nv=7)", True), ("2e-3", "0.0024", True), ("2e-3", "0.0026", False),
])
def test_claims_can_fail(claim, printed, ok):
    """The claim check itself: numbers within half a unit of their last digit, '...' any text, bounds."""
    assert matches(claim, printed) is ok
