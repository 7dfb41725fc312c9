"""A neutral posture that places a free or planar base (a standing robot's pelvis height): the
joint's coordinates as a list, in a Robot's neutral and in a robot.toml's [neutral]."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from test_parity import URDF

import wbc

SEGMENTS = [wbc.Segment("mast", "mast", (0.0, 0.0, 0.0), (0.0, 0.0, 0.6), 0.05)]


def arm(root) -> wbc.Robot:
    return wbc.Robot(pin.buildModelFromUrdf(str(URDF), root), SEGMENTS, urdf_path=URDF)


def test_a_free_and_a_planar_base_take_their_coordinates():
    """The free base's x y z qx qy qz qw and the planar base's x y cos sin are the neutral's first
    coordinates (a quaternion within 1e-6 of unit norm is normalised); the joints keep theirs."""
    half = 0.4
    pose = [0.1, -0.2, 0.79, 0.0, 0.0, np.sin(half), np.cos(half) * (1 + 1e-7)]
    robot = wbc.Robot(arm(pin.JointModelFreeFlyer()).model, SEGMENTS, urdf_path=URDF,
                      neutral={"root_joint": pose, "pitch": 0.3})
    q = robot.neutral()
    np.testing.assert_allclose(q[:7], np.r_[pose[:6], np.cos(half)], atol=1e-12)
    assert q[robot.q_names.index("pitch")] == 0.3
    planar = wbc.Robot(arm(pin.JointModelPlanar()).model, SEGMENTS, urdf_path=URDF,
                       neutral={"root_joint": [0.5, 0.0, np.cos(1.0), np.sin(1.0)]})
    np.testing.assert_allclose(planar.neutral()[:4], [0.5, 0.0, np.cos(1.0), np.sin(1.0)])


@pytest.mark.parametrize("value, match", [
    ([0.0, 0.0, 0.8], "must be its 7 coordinates in pinocchio's order"),
    ([0.0, 0.0, 0.8, 0.0, 0.0, 0.0, 2.0], "quaternion or \\(cos, sin\\) must have norm 1"),
    ([0.0, 0.0, float("nan"), 0.0, 0.0, 0.0, 1.0], "must be its 7 coordinates"),
    ("up", "must be its 7 coordinates"),
])
def test_a_bad_base_pose_is_named(value, match):
    with pytest.raises(ValueError, match=f"neutral of 'root_joint'.*{match}"):
        wbc.Robot(arm(pin.JointModelFreeFlyer()).model, SEGMENTS, urdf_path=URDF, neutral={"root_joint": value})
    with pytest.raises(ValueError, match="neutral of 'pitch' must be a finite number"):
        wbc.Robot(arm(pin.JointModelFreeFlyer()).model, SEGMENTS, urdf_path=URDF, neutral={"pitch": [0.1]})


def test_a_spec_places_its_free_base(tmp_path):
    """robot.toml: base = "free" and [neutral] root_joint = [...] load as the robot's neutral pose; a
    list that is not numbers is refused by the spec, naming the entry."""
    here = wbc.robots.HERE / "justin"
    spec = (here / "robot.toml").read_text().replace('urdf = "justin.urdf"', f'urdf = "{here / "justin.urdf"}"')
    spec = spec.replace('base = "fixed"', 'base = "free"') if 'base = "fixed"' in spec else 'base = "free"\n' + spec
    text = spec.replace("[neutral]\n", "[neutral]\nroot_joint = [0.0, 0.0, 1.2, 0.0, 0.0, 0.0, 1.0]\n", 1)
    (tmp_path / "robot.toml").write_text(text)
    robot = wbc.robots.load_spec(tmp_path / "robot.toml")
    np.testing.assert_allclose(robot.neutral()[:7], [0.0, 0.0, 1.2, 0.0, 0.0, 0.0, 1.0])
    (tmp_path / "robot.toml").write_text(text.replace("[0.0, 0.0, 1.2, 0.0, 0.0, 0.0, 1.0]", '["up"]'))
    with pytest.raises(ValueError, match="neutral.root_joint must be a number .* or a list of numbers"):
        wbc.robots.load_spec(tmp_path / "robot.toml")
