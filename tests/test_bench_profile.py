"""benchmarks/profile_tick.py (make bench's tick taken apart) runs against the current controller
on a few states in both modes: the harness must not rot (it once built Diagnostics positionally
after the record became keyword-only, and make bench stopped there). No timing is asserted."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
import profile_tick  # noqa: E402

import wbc  # noqa: E402


@pytest.mark.parametrize("mode", ["sum", "qp"])
def test_the_tick_profile_runs_on_a_few_states(mode):
    robot = wbc.robots.load("justin")
    q, v = robot.neutral(), np.zeros(robot.nv)
    res = profile_tick.run([(q, v, k * 1e-3) for k in range(5)], mode=mode)
    assert res["mode"] == mode and res["total"] > 0.0
    assert "diagnostics record" in res and "saturation (safety first)" in res
    assert ("QP: rows and the check of tau0" in res) == (mode == "qp")
    assert profile_tick.report(res).splitlines()[0].startswith(f"{mode}-mode tick taken apart")
