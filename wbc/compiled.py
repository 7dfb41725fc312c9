"""The library's numba kernels and numba's cache of them (``cache=True`` on every kernel).

On a machine whose cache is empty the first controller compiles its kernels, about 20 s of CPU;
later processes load them from the cache. :func:`announce` says so when a controller is built on
an empty cache, and how long it took; ``wbc warmup`` (:mod:`wbc.warmup`, run by ``make .venv``)
fills the cache ahead.
"""

from __future__ import annotations

import functools
import sys
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

from numba.core.registry import CPUDispatcher

__all__ = ["announce", "announcing", "cached", "kernels", "stats"]

_announced = False


def kernels() -> list[CPUDispatcher]:
    """The numba kernels defined by the wbc modules imported so far."""
    out = []
    for name, module in list(sys.modules.items()):
        if name == "wbc" or name.startswith("wbc."):
            out += [obj for obj in vars(module).values()
                    if isinstance(obj, CPUDispatcher) and getattr(obj, "__module__", None) == name]
    return out


def cached(kernel: CPUDispatcher) -> bool | None:
    """Whether numba's cache holds an index for this kernel (None: numba does not say)."""
    try:
        return Path(kernel._cache._cache_file._index_path).exists()
    except AttributeError:
        return None


def stats() -> tuple[int, int]:
    """(kernel signatures compiled in this process, signatures loaded from the cache)."""
    compiled = loaded = 0
    for k in kernels():
        compiled += sum(k.stats.cache_misses.values())
        loaded += sum(k.stats.cache_hits.values())
    return compiled, loaded


@contextmanager
def announce(what: str, out=None) -> Iterator[None]:
    """Around the first build of a controller in a process: if numba's cache has none of the
    kernels loaded so far (an empty cache), say on ``out`` (default stderr) that ``what`` compiles
    them now, and afterwards how many it compiled and how long it took. Silent on a filled cache
    and after the first call."""
    global _announced
    empty = False
    if not _announced:
        _announced = True
        known = [c for c in map(cached, kernels()) if c is not None]
        empty = bool(known) and not any(known)
    if not empty:
        yield
        return
    out = sys.stderr if out is None else out
    print(f"wbc: numba's cache is empty: compiling the kernels of {what} (about 20 s of CPU, once; "
          "`wbc warmup` compiles them ahead)", file=out, flush=True)
    start, (before, _) = time.perf_counter(), stats()
    yield
    print(f"wbc: compiled {stats()[0] - before} kernel signatures in {time.perf_counter() - start:.1f} s "
          "into numba's cache", file=out, flush=True)


def announcing(what: str) -> Callable:
    """A decorator: the function runs inside :func:`announce` (for the controllers' constructors)."""
    def decorate(f: Callable) -> Callable:
        @functools.wraps(f)
        def wrapper(*args, **kwargs):
            with announce(what):
                return f(*args, **kwargs)
        return wrapper
    return decorate
