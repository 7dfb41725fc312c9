"""Writes justin.urdf, the Justin-like upper body, from the figures in DESIGN.md.

Run ``python robots/justin/build_urdf.py`` after changing a figure; a test checks that the committed
URDF is what this script writes.

Frames follow REP 103 (x forward, y left, z up). DLR gives the shoulder mounts as (0.19, 0.088,
+-0.256) m in a torso frame whose x runs up the spine, y forward and z sideways; here the same point
is (0.088, +-0.256, 0.19) m in the last torso link. Each arm's base z axis points outwards and 30 deg
down (the tilt), so that the stretched arm at q = 0 points sideways and slightly down.
"""

from __future__ import annotations

import math
from pathlib import Path

HERE = Path(__file__).resolve().parent

TORSO_BASE_HEIGHT = 0.6939
TORSO_LINK = 0.30
SHOULDER = (0.088, 0.256, 0.19)
ARM_TILT = math.radians(30.0)
SHOULDER_ELBOW = 0.40
ELBOW_WRIST = 0.39
WRIST_PALM = 0.10

ARM_LOWER = [-2.967, -2.094, -2.967, -2.094, -2.967, -0.785, -0.785]
ARM_UPPER = [2.967, 2.094, 2.967, 2.094, 2.967, 1.396, 2.356]
ARM_EFFORT = [176.0, 176.0, 100.0, 100.0, 100.0, 38.0, 38.0]
ARM_VELOCITY = [1.92, 1.92, 2.23, 2.23, 3.56, 3.21, 3.21]
# link i of the arm: (mass kg, length m, radius m); the masses add up to 14 kg like an LWR-III.
ARM_LINKS = [(2.7, 0.12, 0.07), (2.7, 0.20, 0.065), (2.5, 0.20, 0.065), (2.5, 0.20, 0.06),
             (1.7, 0.19, 0.06), (1.6, 0.06, 0.055), (0.3, 0.10, 0.05)]
# joint i+1 sits this far along z of arm link i (the joints 2/4/6 give the 0.40/0.39 m lengths).
ARM_OFFSETS = [0.0, SHOULDER_ELBOW / 2, SHOULDER_ELBOW / 2, ELBOW_WRIST / 2, ELBOW_WRIST / 2, 0.0]

TORSO = [  # name, axis, lower, upper, parent offset z, child (mass, length, radius)
    ("torso_1", "0 0 1", -2.967, 2.967, TORSO_BASE_HEIGHT, (4.0, 0.08, 0.12)),
    ("torso_2", "0 1 0", -0.50, 1.57, 0.0, (8.0, TORSO_LINK, 0.11)),
    ("torso_3", "0 1 0", -2.09, 0.50, TORSO_LINK, (8.0, TORSO_LINK, 0.11)),
    ("torso_4", "0 1 0", -2.60, 2.60, TORSO_LINK, (12.0, 0.30, 0.15)),
]
TORSO_EFFORT = 300.0
TORSO_VELOCITY = 1.5


def _inertial(mass: float, length: float, radius: float) -> str:
    """Solid cylinder along z, centre of mass half way up the link."""
    ixx = mass * (3 * radius**2 + length**2) / 12
    izz = mass * radius**2 / 2
    return (f'    <inertial>\n      <origin xyz="0 0 {length / 2:.6g}"/>\n      <mass value="{mass:.6g}"/>\n'
            f'      <inertia ixx="{ixx:.6g}" ixy="0" ixz="0" iyy="{ixx:.6g}" iyz="0" izz="{izz:.6g}"/>\n'
            f'    </inertial>\n')


def _link(name: str, mass: float, length: float, radius: float, colour: str) -> str:
    visual = (f'    <visual>\n      <origin xyz="0 0 {length / 2:.6g}"/>\n'
              f'      <geometry><cylinder radius="{radius:.6g}" length="{length:.6g}"/></geometry>\n'
              f'      <material name="{colour}"/>\n    </visual>\n')
    return f'  <link name="{name}">\n{_inertial(mass, length, radius)}{visual}  </link>\n'


def _joint(name: str, parent: str, child: str, xyz: str, rpy: str, axis: str,
           lower: float, upper: float, effort: float, velocity: float) -> str:
    return (f'  <joint name="{name}" type="revolute">\n    <parent link="{parent}"/>\n'
            f'    <child link="{child}"/>\n    <origin xyz="{xyz}" rpy="{rpy}"/>\n'
            f'    <axis xyz="{axis}"/>\n'
            f'    <limit lower="{lower}" upper="{upper}" effort="{effort}" velocity="{velocity}"/>\n'
            f'  </joint>\n')


def _fixed(name: str, parent: str, child: str, xyz: str) -> str:
    return (f'  <joint name="{name}" type="fixed">\n    <parent link="{parent}"/>\n'
            f'    <child link="{child}"/>\n    <origin xyz="{xyz}" rpy="0 0 0"/>\n  </joint>\n')


def urdf() -> str:
    """The text of justin.urdf."""
    out = ['<?xml version="1.0"?>\n',
           "<!-- Justin-like upper body, written by robots/justin/build_urdf.py from the figures in\n"
           "     DESIGN.md. torso_4 is passive: the controller couples it as q4 = -(q2 + q3)\n"
           "     (robot.toml, [coupling]); URDF mimic joints can follow only one joint. -->\n",
           '<robot name="justin">\n',
           '  <material name="grey"><color rgba="0.6 0.6 0.62 1"/></material>\n',
           '  <material name="orange"><color rgba="0.95 0.55 0.15 1"/></material>\n',
           '  <material name="dark"><color rgba="0.25 0.25 0.28 1"/></material>\n',
           _link("base_link", 30.0, TORSO_BASE_HEIGHT, 0.15, "dark")]
    parent = "base_link"
    for name, axis, lo, hi, z, (m, length, radius) in TORSO:
        child = f"{name}_link"
        out.append(_joint(name, parent, child, f"0 0 {z}", "0 0 0", axis, lo, hi,
                          TORSO_EFFORT, TORSO_VELOCITY))
        out.append(_link(child, m, length, radius, "grey"))
        parent = child
    chest = parent
    for side, sign in (("left", 1.0), ("right", -1.0)):
        x, y, z = SHOULDER
        roll = -sign * (math.pi / 2 + ARM_TILT)
        link_parent = chest
        for i in range(7):
            child = f"{side}_arm_link{i + 1}"
            if i == 0:
                xyz, rpy = f"{x} {sign * y} {z}", f"{roll:.12g} 0 0"
            else:
                xyz, rpy = f"0 0 {ARM_OFFSETS[i - 1]}", "0 0 0"
            axis = "0 0 1" if i % 2 == 0 else "0 1 0"
            out.append(_joint(f"{side}_arm_{i + 1}", link_parent, child, xyz, rpy, axis,
                              ARM_LOWER[i], ARM_UPPER[i], ARM_EFFORT[i], ARM_VELOCITY[i]))
            m, length, radius = ARM_LINKS[i]
            out.append(_link(child, m, length, radius, "orange" if i % 2 else "grey"))
            link_parent = child
        out.append(_fixed(f"{side}_tcp_joint", link_parent, f"{side}_tcp", f"0 0 {WRIST_PALM}"))
        out.append(f'  <link name="{side}_tcp"/>\n')
    out.append("</robot>\n")
    return "".join(out)


if __name__ == "__main__":
    (HERE / "justin.urdf").write_text(urdf())
