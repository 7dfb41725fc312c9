"""A two-armed URDF built from boxes, cylinders and spheres only, which no tool has seen: a base
box, a torso cylinder on a yaw joint, two three-joint arms with cylinder links and sphere hands, a
2 cm wrist link (to be merged into its parent) and a continuous wheel under the base (to be locked)."""

from __future__ import annotations

from pathlib import Path

INERTIAL = ('<inertial><mass value="{m}"/><origin xyz="0 0 0"/>'
            '<inertia ixx="{i}" iyy="{i}" izz="{i}" ixy="0" ixz="0" iyz="0"/></inertial>')


def _link(name: str, shape: str, origin: str = "0 0 0", rpy: str = "0 0 0", mass: float = 1.0,
          collision: bool = True) -> str:
    geom = f'<origin xyz="{origin}" rpy="{rpy}"/><geometry>{shape}</geometry>'
    body = f"<visual>{geom}</visual>" + (f"<collision>{geom}</collision>" if collision else "")
    return f'<link name="{name}">{INERTIAL.format(m=mass, i=0.01 * mass)}{body}</link>'


def _joint(name: str, kind: str, parent: str, child: str, xyz: str, axis: str = "0 0 1", rpy: str = "0 0 0",
           lo: float = -2.0, hi: float = 2.0) -> str:
    limit = f'<limit lower="{lo}" upper="{hi}" effort="50" velocity="2"/>' if kind in ("revolute", "prismatic") \
        else '<limit effort="50" velocity="2"/>' if kind == "continuous" else ""
    return (f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
            f'<origin xyz="{xyz}" rpy="{rpy}"/><axis xyz="{axis}"/>{limit}</joint>')


def primitive_urdf(path: str | Path) -> Path:
    """Write the URDF to path and return it."""
    parts = ['<?xml version="1.0"?>', '<robot name="primitive_twin">',
             _link("base", '<box size="0.4 0.3 0.2"/>', "0 0 0.1", mass=10.0),
             _link("wheel", '<cylinder radius="0.05" length="0.03"/>', rpy="1.5708 0 0", mass=0.5),
             _joint("wheel_joint", "continuous", "base", "wheel", "0 0.17 0", axis="0 1 0"),
             _link("torso", '<cylinder radius="0.1" length="0.5"/>', "0 0 0.25", mass=8.0),
             _joint("torso_yaw", "revolute", "base", "torso", "0 0 0.2", lo=-1.5, hi=1.5)]
    for side, y in (("left", 1), ("right", -1)):
        parts += [
            _link(f"{side}_shoulder", '<sphere radius="0.06"/>', mass=1.0),
            _joint(f"{side}_shoulder_pitch", "revolute", "torso", f"{side}_shoulder", f"0 {0.17 * y} 0.45",
                   axis="0 1 0", lo=-2.5, hi=2.5),
            _link(f"{side}_upper", '<cylinder radius="0.04" length="0.3"/>', "0.15 0 0", "0 1.5708 0", mass=1.5),
            _joint(f"{side}_shoulder_yaw", "revolute", f"{side}_shoulder", f"{side}_upper", "0 0 0", lo=-1.5, hi=1.5),
            _link(f"{side}_fore", '<cylinder radius="0.035" length="0.28"/>', "0.14 0 0", "0 1.5708 0", mass=1.0),
            _joint(f"{side}_elbow", "revolute", f"{side}_upper", f"{side}_fore", "0.3 0 0", axis="0 1 0",
                   lo=-2.4, hi=0.1),
            _link(f"{side}_wrist", '<box size="0.02 0.02 0.02"/>', mass=0.2),
            _joint(f"{side}_wrist_roll", "revolute", f"{side}_fore", f"{side}_wrist", "0.28 0 0", axis="1 0 0",
                   lo=-3.0, hi=3.0),
            _link(f"{side}_hand", '<sphere radius="0.045"/>', "0.05 0 0", mass=0.5, collision=False),
            _joint(f"{side}_hand_pitch", "revolute", f"{side}_wrist", f"{side}_hand", "0.01 0 0", axis="0 1 0",
                   lo=-1.5, hi=1.5),
            f'<link name="{side}_tcp"/>',
            _joint(f"{side}_tcp_joint", "fixed", f"{side}_hand", f"{side}_tcp", "0.09 0 0"),
        ]
    parts.append("</robot>")
    path = Path(path)
    path.write_text("\n".join(parts))
    return path
