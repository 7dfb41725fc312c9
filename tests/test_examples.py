"""Every example runs (short durations) and prints what its guide says it prints."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

EXPECTED = {
    "compose_task_stack.py": [r"minimum clearance: 0\.\d+ m", "capsules touched: no"],
    "switch_modes.py": [r"sum -> qp: minimum clearance 0\.\d+ m, largest torque step around the switch",
                        "wrote out/switch_modes.png"],
    "master_slave.py": [r"master left: TCP error [\d.]+ mm, slave right moved", r"master right: TCP error"],
    "custom_potential.py": [r"potential check: max \|-dU/dc - h\| = \d\.\d+e-(0[7-9]|1\d) N",
                            r"minimum clearance with the quadratic shape: 0\.\d+ m"],
    "custom_robot.py": [r"Robot\('twoarm', nq=6", r"minimum clearance: 0\.\d+ m"],
    "replay_to_html.py": [r"wrote out/replay.html \([\d.]+ MB\)"],
    "velocity_mode.py": [r"sum: minimum clearance 0\.\d+ m", r"qp: minimum clearance 0\.\d+ m, .* solver fallbacks 0"],
    "humanoid_push.py": [r"qp: 1 pushes, fell: False; soles slipped \d+\.\d mm; smallest clearance 0\.\d+ m; "
                         r"controller fallbacks 0", "wrote out/humanoid_push.png"],
    "human_reach.py": [r"sum: closest approach of the person 0\.\d+ m, peak avoidance torque [\d.]+ N m",
                       r"wrote out/human_reach.html \([\d.]+ MB\)"],
}


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_example_runs_and_prints(name, tmp_path):
    import re

    env = dict(os.environ, WBC_EXAMPLE_DURATION="1.0", MPLBACKEND="Agg")
    proc = subprocess.run([sys.executable, str(ROOT / "examples" / name)], cwd=tmp_path, env=env,
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    for pattern in EXPECTED[name]:
        assert re.search(pattern, proc.stdout), f"{name}: {pattern!r} not in\n{proc.stdout}"


def test_every_example_is_tested():
    scripts = {p.name for p in (ROOT / "examples").glob("*.py") if not p.name.startswith("_")}
    assert scripts == set(EXPECTED)
