"""Timing helpers shared by the benchmarks: per-call perf_counter samples and their statistics."""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence

import numpy as np


def sample(fn: Callable[[object], object], inputs: Sequence, repeat: int = 1, warmup: int = 200) -> np.ndarray:
    """Seconds per call of fn(x), one sample per call, cycling over inputs until len(inputs) * repeat calls."""
    for k in range(min(warmup, len(inputs) * repeat)):
        fn(inputs[k % len(inputs)])
    n = len(inputs) * repeat
    out = np.empty(n)
    clock = time.perf_counter
    for k in range(n):
        x = inputs[k % len(inputs)]
        t0 = clock()
        fn(x)
        out[k] = clock() - t0
    return out


def ticker(ctrl) -> Callable[[Sequence], np.ndarray]:
    """fn((q, v, t, ...)) = ctrl.compute(q, v, t): a replay of recorded states, which starts a new
    run (ctrl.reset(), about a microsecond) where the states' time wraps around."""
    last = [np.inf]

    def tick(x):
        if x[2] < last[0]:
            ctrl.reset()
        last[0] = x[2]
        return ctrl.compute(x[0], x[1], x[2])

    return tick


def stats(samples: np.ndarray) -> dict[str, float]:
    """Median, p99 and p99.9 in microseconds."""
    us = samples * 1e6
    return {"median_us": float(np.median(us)), "p99_us": float(np.percentile(us, 99)),
            "p999_us": float(np.percentile(us, 99.9)), "n": int(us.size)}


def interleaved(fns: dict[str, Callable[[object], object]], inputs: Sequence, rounds: int = 10,
                repeat: int = 1) -> dict[str, np.ndarray]:
    """Samples of several functions taken in alternating rounds, so machine noise hits them alike."""
    out: dict[str, list[np.ndarray]] = {k: [] for k in fns}
    for _ in range(rounds):
        for k, fn in fns.items():
            out[k].append(sample(fn, inputs, repeat, warmup=50))
    return {k: np.concatenate(v) for k, v in out.items()}


def placo_line(name: str, c: dict, width: int, digits: int) -> str:
    """A controller's console line against placo: median and p99 (us, ``digits`` wide) and their
    ratios to placo's (``c["ratio_placo"]``), the name padded to ``width``."""
    f = c["ratio_placo"]
    return (f"    {name:<{width}} median {c['median_us']:{digits}.1f} us, p99 {c['p99_us']:{digits}.1f} us; / placo "
            f"{f['median_us']:.2f}, p99 {f['p99_us']:.2f}")
