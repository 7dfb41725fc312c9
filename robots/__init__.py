"""Robot models and their specs. ``wbc.robots.load("justin")`` returns a :class:`wbc.Robot`.

A robot lives in a folder ``robots/<name>/`` with its URDF and a ``robot.toml`` that gives the URDF
file, the joint coupling, the arms, the neutral posture and the skeleton (segments and exclusions).
"""

from __future__ import annotations

import tomllib
from pathlib import Path

import pinocchio as pin

from wbc.robot import Robot
from wbc.skeleton import Segment, SkeletonError

HERE = Path(__file__).resolve().parent
_SPEC_KEYS = {"name", "urdf", "coupling", "arms", "neutral", "segments", "pairs", "exclude"}
_SEGMENT_KEYS = {"name", "frame", "a", "b", "radius", "allow_point"}


def available() -> list[str]:
    """Names of the robots shipped in this folder."""
    return sorted(p.parent.name for p in HERE.glob("*/robot.toml"))


def load(name: str) -> Robot:
    """Load a shipped robot by name (see :func:`available`)."""
    names = available()
    if name not in names:
        raise ValueError(f"unknown robot {name!r}; available robots are {names}")
    return load_spec(HERE / name / "robot.toml")


def load_spec(path: str | Path) -> Robot:
    """Load a robot from a robot.toml spec; the URDF path in it is relative to the spec's folder."""
    path = Path(path)
    with path.open("rb") as f:
        spec = tomllib.load(f)
    unknown = set(spec) - _SPEC_KEYS
    if unknown:
        raise SkeletonError(f"{path}: unknown keys {sorted(unknown)}; allowed are {sorted(_SPEC_KEYS)}")
    urdf = path.parent / spec["urdf"]
    segments = []
    for k, s in enumerate(spec.get("segments", [])):
        bad = set(s) - _SEGMENT_KEYS
        missing = {"name", "frame", "a", "b", "radius"} - set(s)
        if bad or missing:
            raise SkeletonError(f"{path}: segments[{k}] ({s.get('name')!r}): unknown keys {sorted(bad)}, "
                                f"missing keys {sorted(missing)}")
        segments.append(Segment(s["name"], s["frame"], tuple(s["a"]), tuple(s["b"]), float(s["radius"]),
                                bool(s.get("allow_point", False))))
    pairs = spec.get("pairs")
    return Robot(pin.buildModelFromUrdf(str(urdf)), segments,
                 pairs=None if pairs is None else [tuple(p) for p in pairs],
                 exclude=[tuple(p) for p in spec.get("exclude", [])],
                 coupling=spec.get("coupling"), arms=spec.get("arms"), neutral=spec.get("neutral"),
                 urdf_path=urdf, name=spec.get("name", path.parent.name))
