"""Shared fixtures (robots loaded once per session, a State at rest) and a session check that the
tests write nothing into the checkout (only under pytest's temporary folders)."""

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import wbc.robots

from wbc.model.urdf import example_robot_data, load_urdf

ROOT = Path(__file__).resolve().parent.parent
sys.path.append(str(ROOT))  # the extensions of docs/extending.md import as examples.extensions.<name>
TWO_ARM = Path(__file__).parent / "data" / "two_arm" / "robot.toml"
# folders and files that running Python, pytest, hypothesis, numba or ruff may create, and build/ (the
# docs' site, TSID's venv: the make targets' outputs)
CACHES = {".git", ".venv", "build", "__pycache__", ".pytest_cache", ".hypothesis", ".ruff_cache"}
CACHE_SUFFIXES = (".pyc", ".nbi", ".nbc", ".egg-info")
UNTRACKED = pytest.StashKey[set]()  # the untracked files when the session started
pytest_plugins = ("inputs",)  # the bad-input tables' shared objects (fixture row_objects)


def files_in_checkout() -> set[str] | None:
    """Every file of the checkout that git does not track, caches left out (None outside a git checkout)."""
    try:
        tracked = subprocess.run(["git", "ls-files", "-z"], cwd=ROOT, capture_output=True, check=True).stdout
    except (OSError, subprocess.CalledProcessError):
        return None
    tracked_set = set(tracked.decode().split("\0"))
    found = set()
    for folder, dirs, names in os.walk(ROOT):
        dirs[:] = [d for d in dirs if d not in CACHES and not d.endswith(CACHE_SUFFIXES)]
        rel = Path(folder).relative_to(ROOT)
        found |= {str(rel / n) if str(rel) != "." else n for n in names if not n.endswith(CACHE_SUFFIXES)}
    return found - tracked_set


def pytest_sessionstart(session):
    session.config.stash[UNTRACKED] = files_in_checkout()


def pytest_sessionfinish(session, exitstatus):
    """Fail the run when a test left a new file in the checkout (set WBC_ALLOW_NEW_FILES=1 to only warn,
    e.g. while someone else edits the same checkout)."""
    before = session.config.stash.get(UNTRACKED, None)
    after = files_in_checkout() if before is not None else None
    new = sorted(after - before) if after is not None else []
    if not new:
        return
    reporter = session.config.pluginmanager.get_plugin("terminalreporter")
    message = "tests wrote into the checkout (write under tmp_path instead): " + ", ".join(new)
    if reporter is not None:
        reporter.ensure_newline()
        reporter.write_line(message, red=True)
    if os.environ.get("WBC_ALLOW_NEW_FILES") != "1":
        session.exitstatus = pytest.ExitCode.TESTS_FAILED


@pytest.fixture(scope="session")
def justin():
    return wbc.robots.load("justin")


@pytest.fixture(scope="session")
def two_arm():
    """The small two-arm robot of tests/data/two_arm (4 revolute joints, 5 capsules, no meshes)."""
    return wbc.robots.load_spec(TWO_ARM)


@pytest.fixture(scope="module")
def state(justin):
    """A State of justin, at its neutral posture and at rest when a module starts (its tests update it;
    module scope, so that hypothesis tests may take it)."""
    st = wbc.State(justin)
    st.update(justin.neutral(), np.zeros(justin.nv))
    return st


def build_baxter() -> wbc.Robot:
    """Baxter from example-robot-data (the ``robots`` extra, which make test installs): its own
    URDF limits (wrists 15 N m), its mimic fingers read into the coupling, a skeleton of seven
    capsules, both arms bent in front of the torso."""
    robots = example_robot_data()
    if robots is None:
        pytest.skip("example-robot-data is not installed (pip install -e '.[robots]')")
    model, coupling, offset = load_urdf(robots / "baxter_description" / "urdf" / "baxter.urdf")
    segments = [wbc.Segment("torso", "torso", (0.0, 0.0, 0.0), (0.0, 0.0, 0.6), 0.17)]
    for side in ("left", "right"):
        segments += [wbc.Segment(f"{side}_upper", f"{side}_upper_elbow", (0.0, 0.0, -0.1), (0.0, 0.0, 0.25), 0.07),
                     wbc.Segment(f"{side}_fore", f"{side}_upper_forearm", (0.0, 0.0, -0.1), (0.0, 0.0, 0.25), 0.06),
                     wbc.Segment(f"{side}_hand", f"{side}_hand_link", (0.0, 0.0, -0.05), (0.0, 0.0, 0.12), 0.05)]
    arms = {s: {"joints": [f"{s}_{j}" for j in ("s0", "s1", "e0", "e1", "w0", "w1", "w2")], "tcp": f"{s}_gripper"}
            for s in ("left", "right")}
    sign = {"left": 1.0, "right": -1.0}
    neutral = {f"{s}_{j}": v * (sign[s] if j in ("s0", "e0") else 1.0) for s in ("left", "right")
               for j, v in (("s0", 0.3), ("s1", -0.6), ("e0", -0.3), ("e1", 1.6), ("w1", 0.6))}
    return wbc.Robot(model, segments, coupling=coupling, coupling_offset=offset, arms=arms, neutral=neutral,
                     name="baxter")


@pytest.fixture(scope="session")
def baxter():
    return build_baxter()
