"""Write dual_panda.urdf: two Franka Pandas of example-robot-data 6 on a shared base.

The base is a 0.60 x 0.90 x 0.10 m plate (its top at z = 0.80 m on a 0.70 m column); the
Pandas stand on it 0.60 m apart (y = +-0.30 m), both facing +x. Every link, joint, limit and
inertia is the Panda's own, renamed with a left_ / right_ prefix; the meshes stay in
example-robot-data (package:// URIs). Run: python robots/dual_panda/build_urdf.py
"""

from __future__ import annotations

import copy
import xml.etree.ElementTree as ET
from pathlib import Path

from wbc.model.urdf import example_robot_data

HERE = Path(__file__).resolve().parent
SEPARATION = 0.60  #: distance between the two Pandas' bases (m)
HEIGHT = 0.80  #: the plate's top above the floor (m)


def _box_link(name: str, size: str, xyz: str, mass: float) -> ET.Element:
    link = ET.Element("link", name=name)
    inertial = ET.SubElement(link, "inertial")
    ET.SubElement(inertial, "origin", xyz=xyz, rpy="0 0 0")
    ET.SubElement(inertial, "mass", value=str(mass))
    ET.SubElement(inertial, "inertia", ixx="1", iyy="1", izz="1", ixy="0", ixz="0", iyz="0")
    for kind in ("visual", "collision"):
        el = ET.SubElement(link, kind)
        ET.SubElement(el, "origin", xyz=xyz, rpy="0 0 0")
        ET.SubElement(ET.SubElement(el, "geometry"), "box", size=size)
    return link


def build() -> str:
    """The dual-Panda URDF text."""
    panda = ET.parse(example_robot_data() / "panda_description" / "urdf" / "panda.urdf").getroot()
    robot = ET.Element("robot", name="dual_panda")
    robot.append(_box_link("base", "0.6 0.9 0.1", f"0 0 {HEIGHT - 0.05}", 20.0))
    column = _box_link("column", "0.2 0.2 0.7", "0 0 0.35", 30.0)
    robot.append(column)
    joint = ET.SubElement(robot, "joint", name="column_joint", type="fixed")
    ET.SubElement(joint, "parent", link="base")
    ET.SubElement(joint, "child", link="column")
    ET.SubElement(joint, "origin", xyz="0 0 0", rpy="0 0 0")
    for side, y in (("left", SEPARATION / 2), ("right", -SEPARATION / 2)):
        names = {el.get("name") for el in panda if el.tag in ("link", "joint")}
        for el in panda:
            if el.tag not in ("link", "joint"):
                continue
            el = copy.deepcopy(el)
            el.set("name", f"{side}_{el.get('name')}")
            for ref in el.iter():
                for attr in ("link", "joint"):
                    if ref.tag in ("parent", "child", "mimic") and ref.get(attr) in names:
                        ref.set(attr, f"{side}_{ref.get(attr)}")
            robot.append(el)
        mount = ET.SubElement(robot, "joint", name=f"{side}_mount", type="fixed")
        ET.SubElement(mount, "parent", link="base")
        ET.SubElement(mount, "child", link=f"{side}_panda_link0")
        ET.SubElement(mount, "origin", xyz=f"0 {y} {HEIGHT}", rpy="0 0 0")
    ET.indent(robot)
    return '<?xml version="1.0"?>\n' + ET.tostring(robot, encoding="unicode") + "\n"


if __name__ == "__main__":
    (HERE / "dual_panda.urdf").write_text(build())
    print(f"wrote {HERE / 'dual_panda.urdf'}")
