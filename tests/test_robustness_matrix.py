"""benchmarks/robustness_matrix.py (issue 21's done-when): one short case through the harness on
every run (the harness must not rot), and, marked slow, Justin's rows of the matrix in both plants
held to the done-when limits: contact free, |v| / vmax <= 1.5 outside the push's transients for an
untold 3 ms and for a told 2 ms with a biased, noisy tau_ext, <= 1.0 at rest with tau_ext noise
told 2 ms. No timing is asserted (the machines are shared)."""

from __future__ import annotations

import importlib.util
import math
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
import robustness_matrix as rm  # noqa: E402

from wbc.control.controller import Controller  # noqa: E402

HAS_MUJOCO = importlib.util.find_spec("mujoco") is not None


def test_one_short_case_through_the_harness(justin):
    original = Controller.compute
    row = rm.run_case(justin, "sum", "own", "none", duration=1.2)
    assert Controller.compute is original  # the timing wrapper is removed
    assert row["error"] is None and row["force"] == pytest.approx(100.0)
    assert row["ticks"] == 1200 and row["ok"] and not row["contact"]
    assert 0.0 < row["outside_speed"] <= row["peak_speed"] < 1.5
    assert row["outside_joint"] in justin.v_names and row["fallbacks"] == 0
    for key in ("tick_median_us", "tick_p999_us", "tick_max_us", "cpu_median_us", "cpu_p999_us", "cpu_max_us",
                "min_clearance", "drift_rad"):
        assert math.isfinite(row[key]) and row[key] > 0, key
    assert row["tick_median_us"] <= row["tick_p999_us"] <= row["tick_max_us"]
    failed = rm.run_case(justin, "qp", "own", "arm_push", duration=1.0)  # too short for arm_push's pushes
    assert failed["error"].startswith("ValueError: duration must be > 1.273 s") and not failed["ok"]
    res = {"meta": {"commit": "abc", "started": "now", "cpus": 2, "loadavg_start": (1.0, 1.0, 1.0),
                    "loadavg_end": (1.0, 1.0, 1.0)}, "rows": [row, failed]}
    text = rm.table(res)
    assert "| justin | 100.0 | sum | own | none |" in text and "ERR: ValueError: duration must be" in text
    assert len({line.count("|") for line in text.splitlines() if line.startswith("|")}) == 1  # one column count
    assert "| justin | 1 | 1200 |" in rm.tick_summary(res)  # the failed run had no tick
    compact = rm.compact(res).splitlines()
    assert compact[0] == "| robot | case | F (N) | limit | sum own | qp own | min clear (m) | fallb. |"
    assert compact[2].startswith(f"| justin | none | 100.0 | 1.5 | {row['outside_speed']:.2f} |  |")
    assert compact[3] == "| justin | arm_push | 50.0 | - |  | ERR | - | 0 |"  # arm_push: resistible_force, cap 50 N


def test_tick_times_grow_past_their_capacity_in_order():
    times = rm.TickTimes(capacity=4)
    for k in range(11):
        times.add(float(k), -float(k))
    got = times.array()
    assert got.shape == (11, 2) and np.array_equal(got[:, 0], np.arange(11.0)) and np.array_equal(got[:, 1], -got[:, 0])


@pytest.mark.parametrize("mode", ["sum", "qp"])
def test_a_tick_leaves_nothing_for_the_cyclic_collector(justin, mode):
    """Controller.compute keeps no new container object from one tick to the next, so Python's
    cyclic collector (whose collections took 1.4-2.4 ms inside a tick when the timing harness kept a
    tuple per tick) is not driven by the controller: over 400 ticks the tracked objects grow by a
    handful (the last diagnostics record and what it holds), not by hundreds."""
    import gc

    ctrl = rm.arm_stack(justin, mode)
    q, v = justin.neutral(), np.zeros(justin.nv)
    for k in range(5):
        ctrl.compute(q, v, k * 1e-3, np.zeros(justin.nv))
    gc.collect()
    before = len(gc.get_objects())
    for k in range(5, 405):
        ctrl.compute(q, v, k * 1e-3, np.zeros(justin.nv))
    gc.collect()
    assert len(gc.get_objects()) - before < 20


def test_the_transients_are_left_out_after_each_push_starts_and_stops():
    assert rm.push_windows("untold3", 3.0) == [(0.5, 2.5)]
    assert rm.push_windows("rest_noise", 2.0) == []
    (a, b), (c, d) = rm.push_windows("arm_push", 7.0)
    assert (a, c, d) == (0.5, pytest.approx(3.85), 6.5) and b == pytest.approx(3.65)


#: Justin's rows held to the done-when (all of them passed when measured, see the issue 21 report):
#: case -> the limit on |v| / vmax outside the transients
HELD = {"untold3": 1.5, "told2_bias": 1.5, "rest_noise_told2": 1.0}


@pytest.mark.slow
@pytest.mark.parametrize("case", sorted(HELD))
@pytest.mark.parametrize("mode", ["sum", "qp"])
@pytest.mark.parametrize("engine", ["own", "mujoco"])
def test_justin_meets_the_done_when(justin, engine, mode, case, tmp_path, monkeypatch):
    if engine == "mujoco" and not HAS_MUJOCO:
        pytest.skip("mujoco is not installed")
    monkeypatch.chdir(tmp_path)  # MuJoCo writes MUJOCO_LOG.TXT into the working directory on warnings
    row = rm.run_case(justin, mode, engine, case)
    assert row["error"] is None, row["error"]
    assert not row["contact"] and row["min_clearance"] > 0.0
    assert row["outside_speed"] <= HELD[case], (row["outside_speed"], row["outside_joint"])
    assert np.isfinite(row["peak_speed"])
