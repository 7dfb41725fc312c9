"""Issue 21, "every spec `wbc skeleton` writes loads": a spec's ``[speed]`` table beside its
``[effort]`` table, and the generator's ``--effort`` / ``--speed`` options, checked by the rule the
spec applies (:func:`wbc.model.spec.limit_violations`). A URDF with placeholder limits (iCub's
``effort="50000" velocity="50000"``) is an error listing the joints and the options to give, and no
file is written; with the options the written spec loads."""

from __future__ import annotations

import re
import tomllib

import pytest
from inputs import PRIM_SPEC, PRIM_URDF_LINE
from primitive_robot import primitive_urdf
from wbc.robots import load_spec

import wbc
from wbc import cli
from wbc.model.generate import expand_limits, skeleton_from_urdf
from wbc.model.spec import limit_violations
from wbc.model.urdf import load_urdf

#: the primitive robot's spec (tests/inputs.py) with a place for top-level keys after its urdf line
SPEC = PRIM_SPEC.replace(PRIM_URDF_LINE, PRIM_URDF_LINE + "\n{top}", 1)
ARM = ("shoulder_pitch", "shoulder_yaw", "elbow", "wrist_roll", "hand_pitch")


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    """The primitive URDF as written (prim.urdf) and with iCub-style placeholders (placeholder.urdf):
    velocity 50000 on the torso and both arms, effort 1e6 on the left arm."""
    d = tmp_path_factory.mktemp("limits")
    text = primitive_urdf(d / "prim.urdf").read_text()
    lines = []
    for line in text.splitlines():
        if 'name="torso_yaw"' in line or any(f'name="{s}_{j}"' in line for s in ("left", "right") for j in ARM):
            line = line.replace('velocity="2"', 'velocity="50000"')
        if any(f'name="left_{j}"' in line for j in ARM):
            line = line.replace('effort="50"', 'effort="1e6"')
        lines.append(line)
    (d / "placeholder.urdf").write_text("\n".join(lines))
    return d


def spec(folder, top: str, urdf: str = "prim.urdf"):
    path = folder / "robot.toml"
    path.write_text(SPEC.format(top=top).replace('"prim.urdf"', f'"{urdf}"'))
    return load_spec(path)


# ---------------------------------------------------------------- the spec's [speed] table

def test_the_speed_table_replaces_the_urdf_velocity_limits(folder):
    r = spec(folder, '[speed]\ntorso_yaw = 0.5\nleft_elbow = 3')
    assert r.velocity_limit[r.joint_index("torso_yaw")] == 0.5
    assert r.velocity_limit[r.joint_index("left_elbow")] == 3.0
    assert r.velocity_limit[r.joint_index("right_elbow")] == 2.0  # the URDF's
    assert "speed" in wbc.model.spec.SPEC_KEYS


def test_the_tables_make_a_placeholder_urdf_load(folder):
    arm = [f"{s}_{j}" for s in ("left", "right") for j in ARM]
    speed = "[speed]\n" + "".join(f"{j} = 2.0\n" for j in ["torso_yaw", *arm])
    effort = "[effort]\n" + "".join(f"left_{j} = 30\n" for j in ARM)
    r = spec(folder, speed + effort, "placeholder.urdf")
    assert max(r.velocity_limit) == 2.0 and max(r.effort_limit) == 50.0


@pytest.mark.parametrize("top, match", [
    ("[speed]\ntorso_yaw = 0", r"speed\.torso_yaw must be a speed limit > 0 \(rad/s or m/s\), at most 1000, got 0$"),
    ("[speed]\ntorso_yaw = -1.0", r"speed\.torso_yaw must be a speed limit > 0 .*got -1\.0$"),
    ("[speed]\ntorso_yaw = 2000", r"speed\.torso_yaw must be a speed limit > 0 \(rad/s or m/s\), at most 1000, "
                                  r"got 2000$"),
    ("[speed]\ntorso_yaw = nan", r"speed\.torso_yaw must be a speed limit > 0 .*got nan$"),
    ("[speed]\ntorso_yaw = inf", r"speed\.torso_yaw must be a speed limit > 0 .*got inf$"),
    ('[speed]\ntorso_yaw = "2"', r"speed\.torso_yaw must be a speed limit > 0 .*got '2'$"),
    ("[speed]\ntorso_yaw = true", r"speed\.torso_yaw must be a speed limit > 0 .*got True$"),
    ("speed = 5", r"speed must be a table, got 5$"),
    ("[speed]\nknee = 1.0", r"speed: 'knee' is not a 1-DoF joint of the model$"),
    ("[speed]\nwheel_joint = 1.0", r"speed: 'wheel_joint' is not a 1-DoF joint of the model$"),  # locked
    ('[speed]\n"left_*" = 1.0', r"speed: 'left_\*' is not a 1-DoF joint of the model$"),  # no patterns in a spec
])
def test_a_bad_speed_entry_is_named(folder, top, match):
    with pytest.raises(wbc.SkeletonError, match=r"robot\.toml: " + match):
        spec(folder, top)


@pytest.mark.parametrize("top, match", [
    ("", r"joint 'torso_yaw': velocity limit 50000 \(rad/s or m/s\) must be > 0, at most 1000: give the joint's real "
         r"limit in the URDF \(<limit velocity=\.\.\.>\) or in the spec's \[speed\] table$"),
    ("[speed]\ntorso_yaw = 2\nleft_shoulder_pitch = 2",
     r"joint 'left_shoulder_pitch': effort limit 1e\+06 \(N m or N\) must be > 0, at most 100000: .*in the spec's "
     r"\[effort\] table$"),
])
def test_a_placeholder_urdf_limit_names_the_table_to_fix_it_in(folder, top, match):
    with pytest.raises(wbc.SkeletonError, match=r"robot\.toml: " + match):
        spec(folder, top, "placeholder.urdf")


# ---------------------------------------------------------------- the generator

def test_limit_violations_list_every_implausible_limit(folder):
    bad = limit_violations(load_urdf(folder / "placeholder.urdf", lock={"wheel_joint": 0.0})[0])
    assert [j for j, key, _ in bad if key == "speed"] == ["torso_yaw", *(f"{s}_{j}" for s in ("left", "right")
                                                                        for j in ARM)]
    assert {(j, x) for j, key, x in bad if key == "effort"} == {(f"left_{j}", 1e6) for j in ARM}


def test_patterns_expand_in_model_order_the_last_one_winning(folder):
    model = load_urdf(folder / "prim.urdf", lock={"wheel_joint": 0.0})[0]
    out = expand_limits(model, "speed", {"left_*": 2.0, "*_elbow": 1.5})
    assert out == {"left_shoulder_pitch": 2.0, "left_shoulder_yaw": 2.0, "left_elbow": 1.5, "left_wrist_roll": 2.0,
                   "left_hand_pitch": 2.0, "right_elbow": 1.5}


@pytest.mark.parametrize("kw, match", [
    ({"speed": {"knee*": 1.0}}, r"^speed: 'knee\*' matches no 1-DoF joint of the model; they are \['torso_yaw', "),
    ({"speed": {"wheel_*": 1.0}}, r"^speed: 'wheel_\*' matches only locked joints \['wheel_joint'\]"),
    ({"effort": {"left_*": 0.0}}, r"^effort\.left_\* must be a torque or force limit > 0 \(N m or N\), at most 100000, "
                                  r"got 0\.0$"),
    ({"effort": {"left_*": 2e5}}, r"^effort\.left_\* must be a torque or force limit > 0 .*got 200000\.0$"),
    ({"speed": {"left_*": True}}, r"^speed\.left_\* must be a speed limit > 0 .*got True$"),
    ({"speed": 5}, r"^speed must be a table \{joint = limit \(rad/s or m/s\)\}, got 5$"),
    ({"speed": {3: 1.0}}, r"^speed: keys must be joint names, got 3$"),
])
def test_bad_limit_arguments_are_named(folder, kw, match):
    with pytest.raises(ValueError, match=match):
        skeleton_from_urdf(folder / "prim.urdf", lock={"wheel_joint": 0.0}, samples=20, **kw)


LOCK = ["--lock", "wheel_joint=0", "--samples", "100"]


def test_placeholders_are_one_error_listing_the_joints_and_the_options(folder, capsys):
    out = folder / "cli" / "robot.toml"
    assert cli.main(["skeleton", str(folder / "placeholder.urdf"), *LOCK, "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and not out.exists() and not out.parent.exists()
    assert err.startswith("wbc skeleton: error: urdf '") and "11 joints of the model have limits a spec refuses" in err
    # grouped by limit and value, the joints as patterns where one covers exactly the offenders
    assert "effort 1e+06 N m or N on left_* (5 joints) (must be > 0, at most 100000)" in err
    assert "velocity 50000 rad/s or m/s on torso_yaw, left_* (5 joints), right_* (5 joints) (must be > 0, at most " \
           "1000)" in err
    assert ("Give their real limits: --effort 'left_*=EFFORT' --speed 'torso_yaw=SPEED' --speed 'left_*=SPEED' "
            "--speed 'right_*=SPEED' (EFFORT in N m or N; SPEED in rad/s or m/s; in Python effort={'left_*': EFFORT}, "
            "speed={'torso_yaw': SPEED, ...}), or correct the URDF's <limit>") in err


def test_a_pattern_is_used_only_where_it_covers_offenders_alone(folder, capsys):
    # left_elbow given: left_* would cover it too, so the left offenders are left_shoulder_* and two names
    args = ["--speed", "right_*=2", "--speed", "left_elbow=2", "--effort", "left_*=30"]
    assert cli.main(["skeleton", str(folder / "placeholder.urdf"), *LOCK, *args]) == 2
    err = capsys.readouterr().err
    assert "5 joints of the model" in err
    assert ("velocity 50000 rad/s or m/s on torso_yaw, left_shoulder_* (2 joints), left_wrist_roll, left_hand_pitch "
            "(must be > 0, at most 1000)") in err
    assert "--effort" not in err.split("Give their real limits:")[1]


def test_the_options_write_a_spec_that_loads(folder, capsys):
    out = folder / "ok" / "robot.toml"
    args = ["--speed", "torso_*=1.5", "--speed", "left_*=2", "--speed", "right_*=2.5", "--speed", "*_elbow=3",
            "--effort", "left_*=30", "--effort", "left_hand_pitch=4.25"]
    assert cli.main(["skeleton", str(folder / "placeholder.urdf"), *LOCK, *args, "-o", str(out)]) == 0
    assert f"wrote {out}" in capsys.readouterr().out
    data = tomllib.loads(out.read_text())
    assert data["speed"] == {"torso_yaw": 1.5, "left_shoulder_pitch": 2.0, "left_shoulder_yaw": 2.0, "left_elbow": 3.0,
                             "left_wrist_roll": 2.0, "left_hand_pitch": 2.0, "right_shoulder_pitch": 2.5,
                             "right_shoulder_yaw": 2.5, "right_elbow": 3.0, "right_wrist_roll": 2.5,
                             "right_hand_pitch": 2.5}
    assert data["effort"] == {"left_shoulder_pitch": 30.0, "left_shoulder_yaw": 30.0, "left_elbow": 30.0,
                              "left_wrist_roll": 30.0, "left_hand_pitch": 4.25}
    r = load_spec(out)
    assert r.velocity_limit[r.joint_index("right_elbow")] == 3.0
    assert r.effort_limit[r.joint_index("left_hand_pitch")] == 4.25
    assert r.effort_limit[r.joint_index("right_hand_pitch")] == 50.0  # the URDF's


def test_a_urdf_without_placeholders_writes_no_limit_tables(folder):
    text = skeleton_from_urdf(folder / "prim.urdf", lock={"wheel_joint": 0.0}, samples=50).toml()
    assert "[speed]" not in text and "[effort]" not in text


@pytest.mark.parametrize("argv, match", [
    (["--speed", "torso_yaw"], r"^wbc skeleton: error: --speed must be JOINT=VALUE with VALUE a number \(a glob "
                               r"pattern may name joints, e\.g\. --speed 'torso_\*=2'\), got 'torso_yaw'$"),
    (["--effort", "left_*=much"], r"^wbc skeleton: error: --effort must be JOINT=VALUE with VALUE a number .*got "
                                  r"'left_\*=much'$"),
    (["--speed", "knee_*=2"], r"^wbc skeleton: error: speed: 'knee_\*' matches no 1-DoF joint of the model"),
    (["--speed", "torso_yaw=5000"], r"^wbc skeleton: error: speed\.torso_yaw must be a speed limit > 0 \(rad/s or "
                                    r"m/s\), at most 1000, got 5000\.0$"),
])
def test_bad_options_are_one_line(folder, capsys, argv, match):
    assert cli.main(["skeleton", str(folder / "prim.urdf"), *LOCK, *argv]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert re.search(match, err.strip()), err
