"""Robot specs: a robot.toml (URDF, coupling, arms, neutral posture, skeleton) read into a :class:`wbc.Robot`
(:func:`read_spec`; :func:`wbc.robots.load_spec` adds the static environment, the ``world`` entries).

Keys: ``name`` (a string); ``urdf`` (required: a path relative to the spec's folder, or ``{package =
"example-robot-data", path = "robots/..."}`` for a file of an installed package's share folder);
``package_dirs`` (folders, given the same two ways, where ``package://`` URIs are resolved; the
URDF's ancestor folders are always searched); ``lock`` ({joint or glob pattern: value}: joints
removed from the model at that value, e.g. fingers, legs, wheels); ``base`` ("fixed", default,
"planar" for a mobile base, or "free"); ``unbounded`` (continuous joints that are controlled as
unbounded joints; any other continuous joint must be locked); ``d_start`` (the avoidance distance
(m) the pairs were chosen for, at most 2); ``effort`` ({joint: limit (N m or N), > 0, at most 1e5}
replacing the URDF's effort limits, e.g. where a spring the URDF leaves out carries an arm);
``speed`` ({joint: limit (rad/s or m/s), > 0, at most 1e3} replacing the URDF's velocity limits,
e.g. where the URDF has placeholders such as iCub's ``velocity="50000"``);
``coupling`` ({coupled joint: {joint: coefficient}}); ``arms`` ({arm: {joints = [joint names], tcp =
frame}}, no joint in two arms); ``unactuated`` (joints without a drive, e.g. a humanoid's free base
``["root_joint"]``); ``soles`` ({name: {frame, centre = [x, y, z], size = [length, width]}}: the
feet's sole rectangles in their frames' xy planes, m, :class:`wbc.model.robot.Sole`); ``neutral``
({joint: value}, within the joint's limits; a joint of
several coordinates as their list, e.g. a free base's ``root_joint = [x, y, z, qx, qy, qz, qw]``);
``segments`` (a list of {name, frame, a = [x, y, z], b = [x, y, z], 0 < radius <= 2, allow_point =
true/false}); ``pairs`` and ``exclude`` (lists of two segment
names); ``world`` (an array of tables ``[[world]]``, the static environment: each a ``name`` and
either a capsule ``a = [x, y, z]``, ``b = [x, y, z]``, ``radius`` or a ``box = {center = [x, y, z],
size = [lx, ly, lz], rpy = [r, p, y]}`` (rpy optional, rad), world frame (m), with an optional
``d_start`` (m) and ``pairs`` (the robot's segments it is paired with, default all); a box becomes
the capsules :func:`wbc.collision.environment.box_capsules` gives; every entry's capsules are static
externals added with :meth:`wbc.Robot.add_external`, clear of the robot at its neutral posture, by
:func:`wbc.collision.environment.add_world`).
Numbers are TOML integers or floats (``true`` is not a number). URDF ``<mimic>`` joints join
the coupling (see :func:`wbc.model.urdf.mimic_coupling`).
"""

from __future__ import annotations

import os
import re
import tomllib
from collections.abc import Mapping
from pathlib import Path

from wbc.geometry import POINT_EPS
from wbc.model.bounds import MAX_D_START, MAX_EFFORT, MAX_RADIUS, MAX_SPEED, in_range
from wbc.model.robot import Robot
from wbc.model.skeleton import Segment, SkeletonError
from wbc.model.urdf import BASES, build, package_share, source_of

SPEC_KEYS = {"name", "urdf", "package_dirs", "lock", "base", "unbounded", "d_start", "effort", "speed", "coupling",
             "arms", "neutral", "segments", "pairs", "exclude", "world", "unactuated", "soles"}
SEGMENT_KEYS = {"name", "frame", "a", "b", "radius", "allow_point"}
ARM_KEYS = {"joints", "tcp"}
#: the limit tables of a spec: {key: (pinocchio's limit, what a value is, its unit, its upper bound)}
LIMIT_TABLES = {"effort": ("effort", "a torque or force limit", "N m or N", MAX_EFFORT),
                "speed": ("velocity", "a speed limit", "rad/s or m/s", MAX_SPEED)}


DIGITS = 4  #: decimals of the numbers a generated spec writes (0.1 mm, 0.1 mrad)


def toml_str(s: str) -> str:
    """s as a TOML basic string."""
    return '"' + s.replace("\\", "\\\\").replace('"', '\\"') + '"'


def toml_key(s: str) -> str:
    """s as a TOML key: bare when it may be, quoted otherwise (a dot or a space in a joint name)."""
    return s if re.fullmatch(r"[A-Za-z0-9_-]+", s) else toml_str(s)


def toml_number(v: float) -> str:
    """v with DIGITS decimals, never "-0.0000"."""
    return f"{round(float(v), DIGITS) + 0.0:.{DIGITS}f}"


def _number(x) -> bool:
    return isinstance(x, int | float) and not isinstance(x, bool)


def read_spec(path: str | Path) -> tuple[Robot, list]:
    """The robot of a robot.toml spec (the URDF path in it relative to the spec's folder) and the
    spec's ``world`` value as written, unchecked: :func:`wbc.robots.load_spec` checks it and adds
    its capsules (:func:`wbc.collision.environment.add_world`).

    Raises:
        SkeletonError: naming the file and the entry, for a missing file, TOML that does not parse,
            unknown or missing keys, values of the wrong type, and whatever :class:`wbc.Robot`
            refuses (unknown joints or frames, a neutral value outside its limits, overlapping
            capsules, ...).
    """
    if not isinstance(path, str | os.PathLike):
        raise SkeletonError(f"path must be a str or a path to a robot.toml, got {path!r}")
    path = Path(path)
    if not path.is_file():
        raise SkeletonError(f"{path}: no such spec file")
    try:
        with path.open("rb") as f:
            spec = tomllib.load(f)
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise SkeletonError(f"{path}: not valid TOML: {exc}") from None

    def fail(msg: str):
        raise SkeletonError(f"{path}: {msg}")

    unknown = set(spec) - SPEC_KEYS
    if unknown:
        fail(f"unknown keys {sorted(unknown)}; allowed are {sorted(SPEC_KEYS)}")
    if "urdf" not in spec:
        fail("missing key 'urdf' (the URDF file, relative to the spec's folder)")
    name = spec.get("name", path.parent.name)
    if not isinstance(name, str) or not name:
        fail(f"name must be a non-empty string, got {name!r}")
    urdf = _location(spec["urdf"], "urdf", path, fail)
    if not urdf.is_file():
        fail(f"urdf {spec['urdf']!r}: no such file {str(urdf)!r}")
    raw_dirs = spec.get("package_dirs", [])
    if not isinstance(raw_dirs, list):
        fail(f"package_dirs must be a list of folders, got {raw_dirs!r}")
    package_dirs = [_location(d, f"package_dirs[{k}]", path, fail) for k, d in enumerate(raw_dirs)]
    for k, d in enumerate(package_dirs):
        if not d.is_dir():
            fail(f"package_dirs[{k}]: no such folder {str(d)!r}")
    base = spec.get("base", "fixed")
    if base not in BASES:
        fail(f"base must be one of {list(BASES)} (a mobile base is 'planar'), got {base!r}")
    unbounded = spec.get("unbounded", [])
    if not isinstance(unbounded, list) or not all(isinstance(j, str) for j in unbounded):
        fail(f"unbounded must be a list of continuous joint names, got {unbounded!r}")
    d_start = spec.get("d_start")
    if d_start is not None and not (_number(d_start) and in_range(d_start, MAX_D_START)):
        fail(f"d_start must be a number > 0 (m), at most {MAX_D_START:g}, got {d_start!r}")

    def table(key: str) -> dict:
        value = spec.get(key, {})
        if not isinstance(value, dict):
            fail(f"{key} must be a table, got {value!r}")
        return value

    lock = table("lock")
    limits = {}
    for key in LIMIT_TABLES:
        try:
            limits[key] = limit_values(key, table(key))
        except ValueError as exc:
            fail(str(exc))
    coupling = table("coupling")
    for cj, terms in coupling.items():
        if not isinstance(terms, dict) or not all(_number(c) for c in terms.values()):
            fail(f"coupling.{cj} must be a table {{joint = coefficient}} of numbers, got {terms!r}")
    arms = table("arms")
    for arm, entry in arms.items():
        if not isinstance(entry, dict):
            fail(f"arms.{arm} must be a table with joints and tcp, got {entry!r}")
        missing, bad = ARM_KEYS - set(entry), set(entry) - ARM_KEYS
        if missing or bad:
            fail(f"arms.{arm}: missing keys {sorted(missing)}, unknown keys {sorted(bad)}")
        joints = entry["joints"]
        if not isinstance(joints, list) or not joints or not all(isinstance(j, str) for j in joints):
            fail(f"arms.{arm}.joints must be a non-empty list of joint names, got {joints!r}")
        if not isinstance(entry["tcp"], str):
            fail(f"arms.{arm}.tcp must be a frame name (a string), got {entry['tcp']!r}")
    neutral = table("neutral")
    for j, value in neutral.items():
        if not _number(value) and not (isinstance(value, list) and value and all(_number(x) for x in value)):
            fail(f"neutral.{j} must be a number (rad or m), or a list of numbers for a joint of several "
                 f"coordinates (root_joint = [x, y, z, qx, qy, qz, qw] for a free base), got {value!r}")
    unactuated = spec.get("unactuated", [])
    if not isinstance(unactuated, list) or not all(isinstance(j, str) for j in unactuated):
        fail(f"unactuated must be a list of joint names (root_joint for a free base), got {unactuated!r}")
    soles = table("soles")
    segments = []
    raw = spec.get("segments", [])
    if not isinstance(raw, list):
        fail(f"segments must be an array of tables ([[segments]]), got {raw!r}")
    for k, s in enumerate(raw):
        if not isinstance(s, dict):
            fail(f"segments[{k}] must be a table, got {s!r}")
        where = f"segments[{k}] ({s.get('name')!r})"
        bad = set(s) - SEGMENT_KEYS
        missing = {"name", "frame", "a", "b", "radius"} - set(s)
        if bad or missing:
            fail(f"{where}: unknown keys {sorted(bad)}, missing keys {sorted(missing)}")
        for key in ("name", "frame"):
            if not isinstance(s[key], str) or not s[key]:
                fail(f"{where}: {key} must be a non-empty string, got {s[key]!r}")
        for key in ("a", "b"):
            if not (isinstance(s[key], list) and len(s[key]) == 3 and all(_number(x) for x in s[key])):
                fail(f"{where}: {key} must be three numbers [x, y, z] (m), got {s[key]!r}")
        if not (_number(s["radius"]) and in_range(s["radius"], MAX_RADIUS)):
            fail(f"{where}: radius must be a number > 0 (m), at most {MAX_RADIUS:g}, got {s['radius']!r}")
        if not isinstance(s.get("allow_point", False), bool):
            fail(f"{where}: allow_point must be true or false, got {s['allow_point']!r}")
        if sum((x - y) ** 2 for x, y in zip(s["a"], s["b"], strict=True)) <= POINT_EPS and not s.get("allow_point"):
            fail(f"{where}: zero-length segment (a == b); add `allow_point = true` to the entry for a sphere")
        segments.append(Segment(s["name"], s["frame"], tuple(s["a"]), tuple(s["b"]), float(s["radius"]),
                                s.get("allow_point", False)))

    def pair_list(key: str) -> list[tuple[str, str]] | None:
        value = spec.get(key)
        if value is None:
            return None
        if not isinstance(value, list):
            fail(f"{key} must be a list of pairs [name, name], got {value!r}")
        for k, p in enumerate(value):
            if not (isinstance(p, list) and len(p) == 2 and all(isinstance(n, str) for n in p)):
                fail(f"{key}[{k}] must be two segment names [name, name], got {p!r}")
        return [tuple(p) for p in value]

    pairs, exclude = pair_list("pairs"), pair_list("exclude") or []
    try:
        source = source_of(urdf, package_dirs, lock, base)
        model, mimic, offset = build(source)
        _check_continuous(model, unbounded)
        set_limits(model, limits)
        _check_limits(model)
        robot = Robot(model, segments, pairs=pairs, exclude=exclude, coupling=mimic | coupling, coupling_offset=offset,
                      arms=arms, neutral=neutral, name=name, source=source, d_start=d_start,
                      unactuated=unactuated, soles=soles)
    except SkeletonError as exc:
        if str(exc).startswith(str(path)):
            raise
        raise SkeletonError(f"{path}: {exc}") from exc
    except ValueError as exc:
        raise SkeletonError(f"{path}: {exc}") from exc
    return robot, spec.get("world", [])


def _location(value, key: str, spec: Path, fail) -> Path:
    """A spec's file or folder entry: a path relative to the spec's folder, or
    {package = name, path = relative path} in an installed package's share folder."""
    if isinstance(value, str) and value:
        return (spec.parent / value).resolve()
    if isinstance(value, dict) and set(value) == {"package", "path"} and all(
            isinstance(v, str) for v in value.values()):
        share = package_share(value["package"])
        if share is None:
            fail(f"{key}: package {value['package']!r} is not installed (no share/{value['package']} folder"
                 + (": pip install -e '.[robots]'" if value["package"] == "example-robot-data" else "") + ")")
        return share / value["path"]
    fail(f"{key} must be a path (a string) or {{package = name, path = path}}, got {value!r}")


def limit_values(key: str, values) -> dict[str, float]:
    """{joint: limit as a float} of a limit table (``key`` "effort" or "speed", :data:`LIMIT_TABLES`),
    each value a number in (0, MAX_EFFORT] N m or N, or (0, MAX_SPEED] rad/s or m/s; a ValueError
    "<key>.<joint> must be ... > 0 (<unit>), at most <upper>, got ..." otherwise. The keys are not
    checked against a model here (:func:`set_limits` does)."""
    _, what, unit, upper = LIMIT_TABLES[key]
    if not isinstance(values, Mapping):
        raise ValueError(f"{key} must be a table {{joint = limit ({unit})}}, got {values!r}")
    out = {}
    for j, value in values.items():
        if not isinstance(j, str):
            raise ValueError(f"{key}: keys must be joint names, got {j!r}")
        if not in_range(value, upper):  # a number, not a bool, NaN fails too
            raise ValueError(f"{key}.{j} must be {what} > 0 ({unit}), at most {upper:g}, got {value!r}")
        out[j] = float(value)
    return out


def set_limits(model, limits: Mapping[str, Mapping[str, float]]) -> None:
    """Write {"effort": {joint: limit}, "speed": {joint: limit}} (values checked by
    :func:`limit_values`) into the model's effortLimit and velocityLimit; every joint must be a
    1-DoF joint of the model (a ValueError "<key>: 'j' is not a 1-DoF joint of the model")."""
    for key, values in limits.items():
        array = getattr(model, f"{LIMIT_TABLES[key][0]}Limit")
        for j, value in values.items():
            if not model.existJointName(j) or model.joints[model.getJointId(j)].nv != 1:
                raise ValueError(f"{key}: {j!r} is not a 1-DoF joint of the model")
            array[model.joints[model.getJointId(j)].idx_v] = float(value)  # in place: pinocchio's own vector


def limit_violations(model) -> list[tuple[str, str, float]]:
    """(joint, table key "effort" or "speed", value) of every 1-DoF joint whose effort or velocity
    limit is not physically plausible: outside (0, MAX_EFFORT] N m or N, (0, MAX_SPEED] rad/s or m/s
    (NaN too), in model order, effort before speed. The one rule a spec (:func:`read_spec`) and
    the generator (:func:`wbc.model.generate.skeleton_from_urdf`) apply to the model's limits."""
    out = []
    for j in range(1, model.njoints):
        if model.joints[j].nv != 1:
            continue
        k = model.joints[j].idx_v
        for key, (limit, _, _, upper) in LIMIT_TABLES.items():
            x = float(getattr(model, f"{limit}Limit")[k])
            if not in_range(x, upper):
                out.append((model.names[j], key, x))
    return out


def _check_limits(model) -> None:
    """Every 1-DoF joint's effort and velocity limits (the URDF's, or the spec's effort and speed)
    must be physically plausible (:func:`limit_violations`); the first that is not is a ValueError
    naming the joint, the range and the fix."""
    bad = limit_violations(model)
    if bad:
        joint, key, x = bad[0]
        limit, _, unit, upper = LIMIT_TABLES[key]
        raise ValueError(f"joint {joint!r}: {limit} limit {x:g} ({unit}) must be > 0, at most {upper:g}: give the "
                         f"joint's real limit in the URDF (<limit {limit}=...>) or in the spec's [{key}] table")


def _check_continuous(model, unbounded: list[str]) -> None:
    """Every continuous joint that is left in the model must be listed in unbounded."""
    continuous = [model.names[j] for j in range(1, model.njoints)
                  if model.joints[j].nq == 2 and model.joints[j].nv == 1]
    for j in unbounded:
        if j not in continuous:
            raise ValueError(f"unbounded: {j!r} is not a continuous joint of the model; they are {continuous}")
    for j in continuous:
        if j not in unbounded:
            raise ValueError(f"joint {j!r} is continuous: lock it with `lock = {{{j} = 0.0}}`, or list it in "
                             f"`unbounded = [\"{j}\"]` and it is controlled as an unbounded joint")
