"""numba's cache of the library's kernels: the notice on an empty cache (wbc.compiled) and
`wbc warmup`, which fills the cache ahead."""

import io

import numpy as np

import wbc
import wbc.compiled as compiled
from wbc.cli import main
from wbc.linalg import cholesky


def test_the_kernels_are_found_and_cached():
    """Every kernel of the imported wbc modules is listed, and (the suite runs after `make .venv`'s
    warmup) numba's cache holds the ones a controller uses."""
    names = {k.__name__ for k in compiled.kernels()}
    assert {"cholesky", "evaluate_pairs", "pair_rows", "kkt_point"} <= names
    assert compiled.cached(cholesky) is True


def test_an_empty_cache_is_announced_once(monkeypatch, justin):
    """With no kernel in the cache, the first controller says that it compiles them and afterwards
    how many and how long; later ones are silent."""
    monkeypatch.setattr(compiled, "_announced", False)
    monkeypatch.setattr(compiled, "cached", lambda kernel: False)
    out = io.StringIO()
    with compiled.announce("a test", out=out):
        wbc.Controller(justin, [wbc.tasks.GravityCompensation(justin)]).compute(justin.neutral(), np.zeros(justin.nv))
    lines = out.getvalue().splitlines()
    assert len(lines) == 2
    assert lines[0].startswith("wbc: numba's cache is empty: compiling the kernels of a test")
    assert "`wbc warmup`" in lines[0]
    assert lines[1].startswith("wbc: compiled ") and "kernel signatures in" in lines[1]
    again = io.StringIO()
    with compiled.announce("a test", out=again):
        pass
    assert again.getvalue() == ""


def test_a_filled_cache_is_silent(monkeypatch):
    monkeypatch.setattr(compiled, "_announced", False)
    out = io.StringIO()
    with compiled.announce("a test", out=out):
        pass
    assert out.getvalue() == ""


def test_wbc_warmup_reports_what_it_compiled(capsys):
    """`wbc warmup` runs every path of a tick once; on the suite's filled cache it loads the kernels
    and compiles none of them."""
    assert main(["warmup"]) == 0
    line = capsys.readouterr().out.strip().splitlines()[-1]
    assert line.startswith("wbc warmup: ") and "kernel signatures compiled" in line
    assert compiled.stats()[1] > 0
