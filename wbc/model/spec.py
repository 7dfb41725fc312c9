"""Robot specs: a robot.toml (URDF, coupling, arms, neutral posture, skeleton) read into a :class:`wbc.Robot`.

Keys: ``name``; ``urdf`` (path relative to the spec's folder); ``coupling`` ({coupled joint:
{joint: coefficient}}); ``arms`` ({arm: {joints, tcp}}); ``neutral`` ({joint: value}); ``segments``
(a list of {name, frame, a, b, radius, allow_point}); ``pairs`` and ``exclude`` (lists of two
segment names). URDF ``<mimic>`` joints join the coupling (see :func:`wbc.model.urdf.mimic_coupling`).
"""

from __future__ import annotations

import tomllib
from pathlib import Path

from wbc.model.robot import Robot
from wbc.model.skeleton import Segment, SkeletonError
from wbc.model.urdf import load_urdf

SPEC_KEYS = {"name", "urdf", "coupling", "arms", "neutral", "segments", "pairs", "exclude"}
SEGMENT_KEYS = {"name", "frame", "a", "b", "radius", "allow_point"}


def load_spec(path: str | Path) -> Robot:
    """Load a robot from a robot.toml spec; the URDF path in it is relative to the spec's folder.

    Raises:
        SkeletonError: naming the entry, for unknown or missing keys.
    """
    path = Path(path)
    with path.open("rb") as f:
        spec = tomllib.load(f)
    unknown = set(spec) - SPEC_KEYS
    if unknown:
        raise SkeletonError(f"{path}: unknown keys {sorted(unknown)}; allowed are {sorted(SPEC_KEYS)}")
    if "urdf" not in spec:
        raise SkeletonError(f"{path}: missing key 'urdf' (the URDF file, relative to the spec's folder)")
    urdf = path.parent / spec["urdf"]
    segments = []
    for k, s in enumerate(spec.get("segments", [])):
        bad = set(s) - SEGMENT_KEYS
        missing = {"name", "frame", "a", "b", "radius"} - set(s)
        if bad or missing:
            raise SkeletonError(f"{path}: segments[{k}] ({s.get('name')!r}): unknown keys {sorted(bad)}, "
                                f"missing keys {sorted(missing)}")
        segments.append(Segment(s["name"], s["frame"], tuple(s["a"]), tuple(s["b"]), float(s["radius"]),
                                bool(s.get("allow_point", False))))
    pairs = spec.get("pairs")
    model, mimic, offset = load_urdf(urdf)
    coupling = mimic | dict(spec.get("coupling", {}))
    return Robot(model, segments,
                 pairs=None if pairs is None else [tuple(p) for p in pairs],
                 exclude=[tuple(p) for p in spec.get("exclude", [])],
                 coupling=coupling, coupling_offset=offset, arms=spec.get("arms"), neutral=spec.get("neutral"),
                 urdf_path=urdf, name=spec.get("name", path.parent.name))
