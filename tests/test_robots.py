"""The shipped real robots: each loads on a fresh machine from example-robot-data, its capsules
enclose every vertex of its meshes, nothing touches at neutral, its spec is what the generator
writes, and the push scenario brings the arms inside d_start and stays contact free in both modes."""

import numpy as np
import pytest

import wbc
from wbc.model.generate import enclosure
from wbc.model.urdf import example_robot_data
from wbc.sim.scenarios import arm_pairs

REAL = ["baxter", "talos", "g1", "tiago", "pr2", "icub", "dual_panda"]

pytestmark = pytest.mark.skipif(example_robot_data() is None,
                                reason="example-robot-data is not installed (pip install -e '.[robots]')")


def test_every_robot_of_the_issue_is_shipped():
    assert set(REAL) | {"justin"} <= set(wbc.robots.available())


@pytest.fixture(scope="module", params=REAL)
def robot(request):
    return wbc.robots.load(request.param)


def test_loads_with_arms_and_a_clear_neutral(robot):
    assert {"left", "right"} <= set(robot.arms) and robot.d_start == pytest.approx(0.10)
    assert len(robot.skeleton.segments) >= 10 and len(robot.skeleton.pairs) > 0
    q = robot.neutral()
    assert np.all(q >= robot.lower) and np.all(q <= robot.upper)
    res = wbc.collision.pairs.PairEvaluator(robot).evaluate(q)
    assert res.clearance.min() > 0.0


def test_capsules_enclose_every_mesh_vertex(robot):
    rows = enclosure(robot, configurations=2)
    assert rows and all(r.enclosed == 1.0 for r in rows), [r for r in rows if r.enclosed < 1.0]


@pytest.mark.parametrize("mode", ["sum", "qp"])
def test_push_through_the_other_arm_and_into_the_torso_is_contact_free(robot, mode):
    """The hand dragged through the other arm's nearest capsule brings pairs of the two arms that
    start beyond d_start inside it, and nothing touches (G1's shoulder, 2 cm from its torso at
    neutral, is what holds its hand back: 4 mm inside)."""
    log = wbc.scenarios.arm_push(robot, mode, progress=False)
    assert np.all(np.isfinite(log.tau))
    cross = log.clearance[:, arm_pairs(robot, "right", "left")]
    entered = (cross[0] >= robot.d_start) & (cross.min(axis=0) < robot.d_start)
    assert entered.any() and cross[:, entered].min() < robot.d_start
    assert log.clearance.min() > 0.0
    assert log.peaks.fallbacks == 0


def test_a_spec_is_what_the_generator_writes():
    """robots/generate_specs.py rebuilds tiago's spec byte for byte (the smallest generation)."""
    from wbc.robots import generate_specs

    committed = (wbc.robots.HERE / "tiago" / "robot.toml").read_text()
    assert generate_specs.generate("tiago")[0] == committed


def test_the_guide_quotes_the_current_talos_report():
    """docs/bring_your_robot.md quotes Talos's report: its summary lines are what the generator says now."""
    from wbc.robots import generate_specs

    guide = (wbc.robots.HERE.parent / "docs" / "bring_your_robot.md").read_text()
    report = generate_specs.generate("talos")[1].splitlines()
    summary = [line for line in report if "segments; worst enclosure" in line or "pairs kept; excluded" in line]
    assert len(summary) == 2 and all(line in guide for line in summary), summary
