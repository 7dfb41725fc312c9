"""Smoke test of benchmarks/bench_ik.py: each library's runner on a very short trajectory returns
finite figures (no durations are asserted)."""

import math
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
import bench_ik  # noqa: E402

TICKS = 50
FIELDS = ("median_us", "p99_us", "min_clearance", "min_clearance_clear_pairs", "right_error_mean", "right_error_max",
          "left_error_mean", "left_error_max", "limit_excess_max")


def _check(x: dict) -> None:
    assert "error" not in x, x.get("error")
    for f in FIELDS:
        assert math.isfinite(x[f]), (f, x[f])
    assert x["n"] == TICKS * 2
    assert x["repeat_q_diff"] < 1e-9  # the second pass repeats the first
    assert 0 <= x["failed_ticks"] <= TICKS


@pytest.mark.parametrize("library", bench_ik.LIBRARIES)
def test_runner_on_justin(library):
    if library.startswith("mink"):
        pytest.importorskip("mink")
    elif library == "pink":
        pytest.importorskip("pink")
    elif library == "wbc":
        pytest.importorskip("wbc.kinematic")
    r = bench_ik.measure("justin", TICKS, libraries=(library,), warmup=2, passes=2)
    assert r["ticks"] == TICKS and r["pairs"] == 19
    x = r["libraries"][library]
    _check(x)
    assert x["failed_ticks"] == 0
    assert x["min_clearance"] > 0.0  # 50 ticks from the neutral posture stay far from contact
    # the library's own capsules are wbc's (mink: MuJoCo geoms, pink: coal)
    for d in r["capsule_check_m"].values():
        assert d < 1e-9


def test_same_problem_for_all():
    """The mapped gains give the damper's slope, and the target goes past the left TCP and back."""
    assert bench_ik.pink_gain() == pytest.approx(bench_ik.XI / (bench_ik.D_INFLUENCE - bench_ik.D_SECURITY))
    assert bench_ik.mink_gain(1e-3) == pytest.approx(bench_ik.pink_gain() * 1e-6)
    p = bench_ik.Problem("justin", 100)
    assert np.allclose(p.right[0], p.home["right"].translation)
    assert np.allclose(p.right[-1], p.home["right"].translation)
    assert np.allclose(p.right[50], p.far)
    assert np.linalg.norm(p.far - p.home["left"].translation) == pytest.approx(bench_ik.PAST)


def test_report_and_missing_library():
    r = bench_ik.measure("justin", 5, libraries=("mink",) if _has("mink") else (), warmup=1)
    r["libraries"]["absent"] = {"error": "not available: test"}
    text = bench_ik.report([r])
    assert "justin" in text and "absent: not available" in text


def _has(module: str) -> bool:
    try:
        __import__(module)
    except ImportError:
        return False
    return True
