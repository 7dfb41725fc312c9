"""``wbc skeleton`` writes only specs that load: on every example-robot-data robot with arms, the
generated robot.toml loads with wbc.robots.load_spec and its controller (wbc.sim.scenarios.arm_stack)
computes a finite torque at neutral, in both modes.

ROBOTS lists the URDFs and the arguments a user passes (``--lock``; ``--arm`` where the tree's leaf
chains do not end at the arms); the robots outside NORMAL are marked slow. The figures of each
(segments, pairs, worst enclosure) are the table of docs/bring_your_robot.md, which
``python tests/test_generate_roundtrip.py`` writes and test_docs_table checks.
"""

from __future__ import annotations

import re
import sys
import tempfile
from pathlib import Path

import numpy as np
import pytest
from wbc.robots import load_spec

from wbc.model.generate import GeneratedSkeleton, arm_chain, skeleton_from_urdf
from wbc.model.urdf import build, example_robot_data, source_of
from wbc.sim.scenarios import arm_stack

SAMPLES = 200  #: random configurations of each collision matrix (the figures depend on it)
DOC = Path(__file__).resolve().parents[1] / "docs" / "bring_your_robot.md"
BEGIN = "<!-- round-trip table: python tests/test_generate_roundtrip.py -->"
END = "<!-- end of the round-trip table -->"

# name: (URDF under example-robot-data's robots folder, --lock {joint or pattern: value}, --arm {arm: TCP} or None)
ROBOTS = {
    "panda": ("panda_description/urdf/panda.urdf", {"panda_finger_joint*": 0.0}, None),
    "ur5": ("ur_description/urdf/ur5_robot.urdf", {}, None),
    "kinova": ("kinova_description/robots/kinova.urdf", {}, None),
    "xarm7": ("xarm_description/urdf/xarm7.urdf", {}, None),
    "z1": ("z1_description/urdf/z1.urdf", {}, None),
    "so101": ("so_arm_description/urdf/so101.urdf", {}, None),
    "baxter": ("baxter_description/urdf/baxter.urdf", {"head_pan": 0.0, "*_gripper_*": 0.0}, None),
    "talos": ("talos_data/robots/talos_reduced.urdf", {"leg_*": 0.0, "gripper_*": 0.0, "head_*": 0.0}, None),
    "g1": ("g1_description/urdf/g1_29dof_rev_1_0.urdf", {"*_hip_*": 0.0, "*_knee_joint": 0.0, "*_ankle_*": 0.0}, None),
    "tiago_dual": ("tiago_description/robots/tiago_dual.urdf",
                   {"caster_*": 0.0, "wheel_*": 0.0, "suspension_*": 0.0, "hand_*": 0.0, "head_*": 0.0}, None),
    "tiago_pro": ("tiago_pro_description/robots/tiago_pro.urdf", {"wheel_*": 0.0},
                  {"left": "gripper_left_base_link", "right": "gripper_right_base_link"}),
    "pr2": ("pr2_description/urdf/pr2.urdf", {"head_*": 0.0, "laser_tilt_mount_joint": 0.0, "*_gripper_*": 0.0}, None),
    "icub": ("icub_description/robots/icub_reduced.urdf", {"l_hip_*": 0.0, "r_hip_*": 0.0, "*_knee": 0.0,
                                                           "*_ankle_*": 0.0}, None),
    "romeo_small": ("romeo_description/urdf/romeo_small.urdf", {}, None),
    "anymal_kinova": ("anymal_b_simple_description/robots/anymal-kinova.urdf", {}, None),
    "b1_z1": ("b1_description/urdf/b1-z1.urdf", {}, None),
    "centauro": ("centauro_description/urdf/centauro.urdf", {"j_wheel_*": 0.0}, None),
}
# a zero-length capsule after rounding (romeo_small), arms named at the grippers' bodies (tiago_pro), legs that
# are not arms (anymal_kinova): the three bugs the round trip was written for
NORMAL = ("romeo_small", "tiago_pro", "anymal_kinova")

pytestmark = pytest.mark.skipif(example_robot_data() is None, reason="example-robot-data is not installed")


def generate(name: str) -> GeneratedSkeleton:
    """The skeleton of ROBOTS[name], generated as `wbc skeleton` would with its arguments."""
    path, lock, tcps = ROBOTS[name]
    urdf = example_robot_data() / path
    arms = None
    if tcps is not None:
        model = build(source_of(urdf, lock=lock))[0]
        arms = {arm: {"joints": arm_chain(model, tcp), "tcp": tcp} for arm, tcp in tcps.items()}
    return skeleton_from_urdf(urdf, lock=lock, arms=arms, samples=SAMPLES, name=name)


def round_trip(name: str, folder: Path) -> dict:
    """Generate ROBOTS[name], write its robot.toml in folder, load it, build both modes' stacks and run
    one tick; the figures of the table."""
    gen = generate(name)
    spec = folder / "robot.toml"
    spec.write_text(gen.toml(spec))
    robot = load_spec(spec)
    assert len(robot.skeleton.segments) == len(gen.fits) and len(robot.skeleton.pairs) == len(gen.pairs) > 0
    for mode in ("sum", "qp"):
        tau = arm_stack(robot, mode).compute(robot.neutral(), np.zeros(robot.nv), 0.0)
        assert tau.shape == (robot.nv,) and np.all(np.isfinite(tau)), (name, mode)
    return {"segments": len(gen.fits), "pairs": len(gen.pairs), "arms": sorted(gen.arms),
            "enclosure": min(f.enclosed for f in gen.fits)}


def _arguments(name: str) -> str:
    _, lock, tcps = ROBOTS[name]
    args = [f"--lock '{k}={v:g}'" for k, v in lock.items()] + [f"--arm {a}={t}" for a, t in (tcps or {}).items()]
    return " ".join(args) or "(none)"


def row(name: str, figures: dict) -> str:
    """The table row of a robot."""
    return (f"| {name} | `{ROBOTS[name][0]}` | {_arguments(name)} | {', '.join(figures['arms'])} | "
            f"{figures['segments']} | {figures['pairs']} | {100 * figures['enclosure']:.2f} % |")


def table(figures: dict[str, dict]) -> str:
    """The docs table of all ROBOTS, between its markers."""
    head = ["| robot | URDF (example-robot-data/robots) | arguments | arms found | segments | pairs "
            "| worst enclosure |",
            "|---|---|---|---|---|---|---|"]
    return "\n".join([BEGIN, *head, *(row(n, figures[n]) for n in ROBOTS), END])


def documented() -> dict[str, str]:
    """{robot: its row} as docs/bring_your_robot.md has them."""
    text = DOC.read_text()
    block = text[text.index(BEGIN):text.index(END)]
    return {m.group(1): m.group(0) for m in re.finditer(r"^\| (\w+) \| `.*$", block, re.MULTILINE)}


@pytest.mark.parametrize("name", [n if n in NORMAL else pytest.param(n, marks=pytest.mark.slow) for n in ROBOTS])
def test_generated_spec_loads_and_runs(name, tmp_path):
    figures = round_trip(name, tmp_path)
    assert documented().get(name) == row(name, figures), "the docs table is out of date: run this file with python"


def test_docs_table_lists_every_robot():
    assert list(documented()) == list(ROBOTS)


if __name__ == "__main__":
    results = {}
    for n in sys.argv[1:] or ROBOTS:
        with tempfile.TemporaryDirectory() as tmp:
            results[n] = round_trip(n, Path(tmp))
        print(row(n, results[n]), flush=True)
    if set(results) == set(ROBOTS):
        text = DOC.read_text()
        DOC.write_text(text[:text.index(BEGIN)] + table(results) + text[text.index(END) + len(END):])
        print(f"wrote the table of {DOC}")
