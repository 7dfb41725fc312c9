"""Regenerate the shipped real robots' specs with ``wbc.skeleton_from_urdf`` (``wbc skeleton``).

Each entry gives what a user would pass on the command line: the URDF, the joints to lock (legs,
grippers, fingers, heads, wheels, casters), the base, the arms and their TCP frames, and TCP
targets for the neutral posture (world, m): hands in front of the body, apart. The generated
robot.toml files were reviewed and committed; run ``python robots/generate_specs.py [name ...]``
to rebuild them (deterministic: seed 0).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

from wbc.model.generate import arm_chain, skeleton_from_urdf
from wbc.model.urdf import build, example_robot_data, source_of

HERE = Path(__file__).resolve().parent


def _erd(path: str) -> Path:
    robots = example_robot_data()
    if robots is None:
        raise SystemExit("example-robot-data is not installed: pip install -e '.[robots]'")
    return robots / path


ROBOTS = {
    "baxter": dict(urdf=lambda: _erd("baxter_description/urdf/baxter.urdf"),
                   lock={"head_pan": 0.0, "*_gripper_*": 0.0},
                   arms={"left": "left_gripper", "right": "right_gripper"},
                   targets={"left_gripper": [0.75, 0.30, 0.25], "right_gripper": [0.75, -0.30, 0.25]}),
    "talos": dict(urdf=lambda: _erd("talos_data/robots/talos_reduced.urdf"),
                  lock={"leg_*": 0.0, "gripper_*": 0.0, "head_*": 0.0},
                  arms={"left": "gripper_left_base_link", "right": "gripper_right_base_link"},
                  targets={"gripper_left_base_link": [0.40, 0.30, 0.10],
                           "gripper_right_base_link": [0.40, -0.30, 0.10]}),
    "g1": dict(urdf=lambda: _erd("g1_description/urdf/g1_29dof_rev_1_0.urdf"),
               lock={"*_hip_*": 0.0, "*_knee_joint": 0.0, "*_ankle_*": 0.0},
               arms={"left": "left_rubber_hand", "right": "right_rubber_hand"},
               targets={"left_rubber_hand": [0.30, 0.22, 0.15], "right_rubber_hand": [0.30, -0.22, 0.15]}),
    "tiago": dict(urdf=lambda: _erd("tiago_description/robots/tiago_dual.urdf"),
                  lock={"caster_*": 0.0, "wheel_*": 0.0, "suspension_*": 0.0, "hand_*": 0.0, "head_*": 0.0},
                  arms={"left": "arm_left_tool_link", "right": "arm_right_tool_link"},
                  targets={"arm_left_tool_link": [0.55, 0.30, 0.95], "arm_right_tool_link": [0.55, -0.30, 0.95]}),
    "pr2": dict(urdf=lambda: _erd("pr2_description/urdf/pr2.urdf"),
                lock={"head_*": 0.0, "laser_tilt_mount_joint": 0.0, "*_gripper_*": 0.0},
                # the URDF leaves out the shoulders' counterbalance springs, which carry the arms' weight
                # (41.8 N m at neutral against the motors' 30 N m): the limits stand for motor plus spring
                effort={"l_shoulder_lift_joint": 80.0, "r_shoulder_lift_joint": 80.0},
                arms={"left": "l_gripper_tool_frame", "right": "r_gripper_tool_frame"},
                targets={"l_gripper_tool_frame": [0.65, 0.25, 0.85], "r_gripper_tool_frame": [0.65, -0.25, 0.85]}),
    "icub": dict(urdf=lambda: _erd("icub_description/robots/icub_reduced.urdf"),
                 lock={"l_hip_*": 0.0, "r_hip_*": 0.0, "*_knee": 0.0, "*_ankle_*": 0.0},
                 arms={"left": "l_hand", "right": "r_hand"}, targets=None),
    "dual_panda": dict(urdf=lambda: HERE / "dual_panda" / "dual_panda.urdf",
                       lock={"*_finger_joint*": 0.0},
                       arms={"left": "left_panda_hand_tcp", "right": "right_panda_hand_tcp"},
                       targets={"left_panda_hand_tcp": [0.45, 0.22, 1.20],
                                "right_panda_hand_tcp": [0.45, -0.22, 1.20]}),
}


def generate(name: str, samples: int = 2000) -> tuple[str, str]:
    """(robot.toml text, report) of robots/<name>, generated afresh."""
    cfg = ROBOTS[name]
    urdf = cfg["urdf"]()
    model = build(source_of(urdf, lock=cfg["lock"]))[0]
    arms = {arm: {"joints": arm_chain(model, tcp), "tcp": tcp} for arm, tcp in cfg["arms"].items()}
    t0 = time.perf_counter()
    gen = skeleton_from_urdf(urdf, lock=cfg["lock"], arms=arms, targets=cfg["targets"], samples=samples, name=name)
    text = gen.toml(HERE / name / "robot.toml")
    if cfg.get("effort"):
        text += "\n# effort limits (N m) replacing the URDF's; see robots/generate_specs.py\n[effort]\n"
        text += "".join(f"{j} = {v}\n" for j, v in cfg["effort"].items())
    return text, f"== {name} ({time.perf_counter() - t0:.1f} s)\n{gen.report()}"


if __name__ == "__main__":
    for name in sys.argv[1:] or ROBOTS:
        text, report = generate(name)
        (HERE / name).mkdir(exist_ok=True)
        (HERE / name / "robot.toml").write_text(text)
        print(report, flush=True)
