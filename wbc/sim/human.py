"""A tracked person as ten :class:`wbc.External` capsules, set from motion-capture markers, and a
recorded marker trajectory to drive it (paper sec. IV, humans in the workspace).

Markers (:data:`MARKERS`) are points of the body in the world frame (m): the head's centre, the
chest (the thoracic joint, mid-sternum height), the pelvis (the lumbar joint) and, per side, the
shoulder, elbow and wrist joints, the hand (its centre of mass, past the palm) and the hip joint.
Each capsule of :data:`PARTS` spans two markers (:data:`ENDS`), except the head's, which runs from
the head's centre towards the shoulders' midpoint for ``body.head_height`` (down to the neck
joint), so that it covers the neck too.

The default body (:class:`HumanBody`) is example-robot-data's ``human_description`` model (the
Gepetto team's 36-DoF ISB human), whose URDF has y up, x forward and z to the right.
"""

from __future__ import annotations

import csv
from collections.abc import Callable, Mapping
from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np

from wbc.checks import numbers, positive, string
from wbc.collision.externals import External

#: the marker names :meth:`Human.set` and :class:`HumanMotion` expect
MARKERS = ("head", "chest", "pelvis", "left_shoulder", "right_shoulder", "left_elbow", "right_elbow",
           "left_wrist", "right_wrist", "left_hand", "right_hand", "left_hip", "right_hip")

#: the capsules of a :class:`Human`, named f"{name}_{part}"
PARTS = ("head", "torso", "shoulders", "hips", "left_upper_arm", "left_forearm", "left_hand",
         "right_upper_arm", "right_forearm", "right_hand")

#: the two markers each part's capsule spans (a, b); the head's b is the neck point (module docstring)
ENDS = {"head": ("head", "neck"), "torso": ("chest", "pelvis"), "shoulders": ("left_shoulder", "right_shoulder"),
        "hips": ("left_hip", "right_hip"),
        **{f"{s}_upper_arm": (f"{s}_shoulder", f"{s}_elbow") for s in ("left", "right")},
        **{f"{s}_forearm": (f"{s}_elbow", f"{s}_wrist") for s in ("left", "right")},
        **{f"{s}_hand": (f"{s}_wrist", f"{s}_hand") for s in ("left", "right")}}

#: where a Human stands (floor point, world, m) until its first :meth:`Human.set`: out of every d_start
PARKED = (100.0, 0.0, 0.0)

#: the default activation distances (m) per part; the parts not listed use the avoidance task's
DEFAULT_D_START = {"head": 0.25, "torso": 0.20}

# Lengths (m) from example-robot-data's robots/human_description/robots/human.urdf, joint <origin>s
# in the parent link (y up): the elbow and wrist joints are 0.276 and 0.287 below the shoulder and
# elbow; the URDF has no frame past the wrist, so the hand marker is the hand link's centre of mass,
# 0.153 below the wrist (its <inertial> origin). The clavicles sit 0.176 above the thoracic joint and
# the shoulders 0.075 below them and 0.21 to either side: shoulder width 0.42, 0.101 above the
# chest. The thoracic joint is 0.223 above the lumbar one (torso), the cervical joint 0.25 above the
# thoracic one (neck), the head's centre of mass 0.131 above the cervical joint. The hip joints are
# 0.1 below the pelvis and 0.082 to either side (width 0.164); knee 0.439 below the hip, ankle 0.44
# below the knee. The URDF's sagittal offsets (<= 0.023) are dropped.
UPPER_ARM = 0.276
FOREARM = 0.287
HAND = 0.153
SHOULDER_WIDTH = 0.42
SHOULDER_HEIGHT = 0.101
TORSO = 0.223
NECK = 0.25
HEAD_HEIGHT = 0.131
HIP_WIDTH = 0.164
HIP_DROP = 0.1
THIGH = 0.439
SHANK = 0.44


@dataclass(frozen=True)
class HumanBody:
    """Segment lengths and capsule radii (m) of a standing adult (defaults: module constants, from
    the human_description URDF; radii cover its meshes with a margin).

    Attributes:
        upper_arm, forearm, hand: shoulder to elbow, elbow to wrist, wrist to hand marker.
        shoulder_width, shoulder_height: between the shoulder joints; their line above the chest.
        torso, neck: chest (thoracic joint) above the pelvis (lumbar joint); neck joint above the chest.
        head_height: the head's centre above the neck joint (the head capsule's length).
        hip_width, hip_drop: between the hip joints; their line below the pelvis.
        thigh, shank: hip to knee, knee to ankle.
        *_radius: the capsule radius of each part (shoulders and hips: the girdles' capsules).
    """

    upper_arm: float = UPPER_ARM
    forearm: float = FOREARM
    hand: float = HAND
    shoulder_width: float = SHOULDER_WIDTH
    shoulder_height: float = SHOULDER_HEIGHT
    torso: float = TORSO
    neck: float = NECK
    head_height: float = HEAD_HEIGHT
    hip_width: float = HIP_WIDTH
    hip_drop: float = HIP_DROP
    thigh: float = THIGH
    shank: float = SHANK
    head_radius: float = 0.11
    torso_radius: float = 0.17
    shoulders_radius: float = 0.07
    hips_radius: float = 0.12
    upper_arm_radius: float = 0.055
    forearm_radius: float = 0.045
    hand_radius: float = 0.05

    def __post_init__(self):
        for f in fields(self):
            positive(f.name, getattr(self, f.name))

    def radius(self, part: str) -> float:
        """The capsule radius (m) of a part of :data:`PARTS` ("left_forearm" -> forearm_radius)."""
        if part not in PARTS:
            raise ValueError(f"part must be one of {list(PARTS)}, got {part!r}")
        return getattr(self, part.removeprefix("left_").removeprefix("right_") + "_radius")


def _points(name: str, value, expected: tuple[str, ...], shape: tuple[int, ...]) -> dict[str, np.ndarray]:
    """A mapping of marker name -> array of shape `shape` as float arrays (NaN allowed), or a
    ValueError naming the argument and the missing, unknown or malformed marker."""
    if not isinstance(value, Mapping):
        raise ValueError(f"{name} must be a mapping of marker name -> position, got {value!r}")
    missing = [m for m in expected if m not in value]
    unknown = [m for m in value if m not in expected]
    if missing or unknown:
        what = ", ".join(f"{kind} {names}" for kind, names in (("missing", missing), ("unknown", unknown)) if names)
        raise ValueError(f"{name}: {what} marker(s); the markers are {list(expected)}")
    out = {}
    for m in expected:
        arr = numbers(f"{name}[{m!r}]", value[m], f"an array of shape {shape} (m or m/s)")
        if arr.shape != shape:
            raise ValueError(f"{name}[{m!r}] must have shape {shape}, got shape {arr.shape}")
        out[m] = arr
    return out


def _neck(head: np.ndarray, mid: np.ndarray, v_head: np.ndarray, v_mid: np.ndarray,
          length: float) -> tuple[np.ndarray, np.ndarray]:
    """The neck point `length` (m) from the head's centre towards the shoulders' midpoint, and its
    velocity (m/s); NaN (a held sample) when either is not finite or they coincide."""
    u = mid - head
    dist = float(np.linalg.norm(u))
    if not (np.isfinite(dist) and dist > 1e-9):
        return np.full(3, np.nan), np.full(3, np.nan)
    n = u / dist
    du = v_mid - v_head
    return head + length * n, v_head + length * (du - n * (n @ du)) / dist


def segment_ends(markers: Mapping[str, np.ndarray], body: HumanBody = HumanBody(),
                 velocities: Mapping[str, np.ndarray] | None = None) -> dict[str, tuple[np.ndarray, ...]]:
    """{part: (a, b, va, vb)}: the end points (3,) of each capsule of :data:`PARTS` in the world (m)
    and, when velocities (m/s) are given, theirs (else va, vb are None); markers and velocities
    map every name of :data:`MARKERS` to a (3,) array."""
    p = _points("markers", markers, MARKERS, (3,))
    v = None if velocities is None else _points("velocities", velocities, MARKERS, (3,))
    mid = (p["left_shoulder"] + p["right_shoulder"]) / 2
    v_mid = np.zeros(3) if v is None else (v["left_shoulder"] + v["right_shoulder"]) / 2
    p["neck"], v_neck = _neck(p["head"], mid, np.zeros(3) if v is None else v["head"], v_mid, body.head_height)
    if v is not None:
        v["neck"] = v_neck
    return {part: (p[a], p[b], None if v is None else v[a], None if v is None else v[b])
            for part, (a, b) in ENDS.items()}


class Human:
    """A tracked person: the ten capsules of :data:`PARTS` as :class:`wbc.External`, named
    f"{name}_{part}", moved by :meth:`set` from markers; until then it stands at :data:`PARKED`.

    Args:
        name: prefix of the capsules' names.
        body: lengths and radii (m).
        d_start: {part: m} activation distance per part (parts not listed: the avoidance task's);
            None gives :data:`DEFAULT_D_START`.
    """

    def __init__(self, name: str = "human", body: HumanBody = HumanBody(),
                 d_start: Mapping[str, float] | None = None):
        self.name = string("name", name)
        if not isinstance(body, HumanBody):
            raise ValueError(f"body must be a HumanBody, got {body!r}")
        self.body = body
        d_start = DEFAULT_D_START if d_start is None else d_start
        if not isinstance(d_start, Mapping) or any(p not in PARTS for p in d_start):
            raise ValueError(f"d_start must be a mapping of part -> m with parts in {list(PARTS)}, got {d_start!r}")
        self.d_start = {p: positive(f"d_start[{p!r}]", d) for p, d in d_start.items()}
        ends = segment_ends(standing_markers(body, floor=PARKED), body)
        #: {part: its External}, in the order of :data:`PARTS`
        self.parts = {p: External(f"{name}_{p}", ends[p][0], ends[p][1], body.radius(p), d_start=self.d_start.get(p))
                      for p in PARTS}

    @property
    def externals(self) -> list[External]:
        """The ten capsules, in the order of :data:`PARTS`."""
        return list(self.parts.values())

    def add_to(self, robot, pairs: list[str] | None = None) -> None:
        """Add every capsule to robot (a :class:`wbc.Robot`, before its States and controllers),
        paired with its segments named in pairs (default: all), see :meth:`wbc.Robot.add_external`."""
        for ext in self.externals:
            robot.add_external(ext, pairs)

    def set(self, markers: Mapping[str, np.ndarray], t: float | None = None,
            velocities: Mapping[str, np.ndarray] | None = None) -> None:
        """Move the capsules to the markers (name -> (3,) world position, m, every name of
        :data:`MARKERS`) at time t (s), with the markers' velocities (same keys, m/s) if the tracker
        gives them, else each capsule estimates its own from t. A marker with NaN (a dropout) makes
        the capsules it ends hold their last pose (:attr:`wbc.External.held`)."""
        if velocities is None and t is None:
            raise ValueError("t (s) is needed to estimate the velocities when velocities are not given")
        for part, (a, b, va, vb) in segment_ends(markers, self.body, velocities).items():
            self.parts[part].set(a, b, va, vb, t=t)

    def __repr__(self) -> str:
        return f"Human({self.name!r}, {len(self.parts)} capsules)"


def standing_markers(body: HumanBody = HumanBody(), floor=(0.0, 0.0, 0.0), forward=(1.0, 0.0, 0.0),
                     ankle_height: float = 0.08) -> dict[str, np.ndarray]:
    """The markers {name: (3,) world position (m)} of a person standing upright on the floor point
    floor (3,), below the pelvis, facing the horizontal direction forward (3,), arms hanging
    slightly forward with the elbows bent 0.3 rad; ankle_height (m) is the ankles' height above
    the soles (the URDF's foot mesh reaches 0.077 m below the ankle joint)."""
    f = numbers("forward", forward, "a (3,) direction")
    if f.shape != (3,) or np.hypot(f[0], f[1]) < 1e-9:
        raise ValueError(f"forward must be a horizontal direction (3,), got {forward!r}")
    f = np.array([f[0], f[1], 0.0]) / np.hypot(f[0], f[1])
    up = np.array([0.0, 0.0, 1.0])
    left = np.cross(up, f)
    ground = numbers("floor", floor, "a (3,) position (m)")
    if ground.shape != (3,):
        raise ValueError(f"floor must have shape (3,), got shape {ground.shape}")
    pelvis = ground + up * (positive("ankle_height", ankle_height) + body.shank + body.thigh + body.hip_drop)
    out = {"pelvis": pelvis, "chest": pelvis + up * body.torso,
           "head": pelvis + up * (body.torso + body.neck + body.head_height)}
    upper = body.upper_arm * (np.cos(0.12) * -up + np.sin(0.12) * f)  # 0.12 rad forward of vertical
    lower = np.cos(0.42) * -up + np.sin(0.42) * f  # the elbow bent 0.3 rad
    for side, s in (("left", 1.0), ("right", -1.0)):
        shoulder = pelvis + up * (body.torso + body.shoulder_height) + left * s * body.shoulder_width / 2
        out[f"{side}_shoulder"] = shoulder
        out[f"{side}_elbow"] = shoulder + upper
        out[f"{side}_wrist"] = shoulder + upper + body.forearm * lower
        out[f"{side}_hand"] = shoulder + upper + (body.forearm + body.hand) * lower
        out[f"{side}_hip"] = pelvis - up * body.hip_drop + left * s * body.hip_width / 2
    return {m: out[m] for m in MARKERS}


class HumanMotion:
    """A recorded marker trajectory.

    Args:
        t: (N,) sample times (s), strictly increasing, N >= 2.
        markers: {marker: (N, 3) world positions (m)} for every name of :data:`MARKERS`; NaN
            entries (dropouts) are allowed and pass through to :meth:`Human.set`.
    """

    def __init__(self, t, markers: Mapping[str, np.ndarray]):
        times = numbers("t", t, "an array (N,) of times (s)")
        if times.ndim != 1 or times.size < 2:
            raise ValueError(f"t must have shape (N,) with N >= 2, got shape {times.shape}")
        if not np.all(np.isfinite(times)):
            raise ValueError(f"t[{int(np.flatnonzero(~np.isfinite(times))[0])}] is not finite")
        bad = np.flatnonzero(np.diff(times) <= 0)
        if bad.size:
            k = int(bad[0]) + 1
            raise ValueError(f"t must be strictly increasing: t[{k}] = {times[k]} after t[{k - 1}] = {times[k - 1]}")
        self.t = times  #: (N,) sample times (s)
        pts = _points("markers", markers, MARKERS, (times.size, 3))
        self.positions = np.stack([pts[m] for m in MARKERS], axis=1)  #: (N, markers, 3) in the order of MARKERS (m)

    @classmethod
    def from_csv(cls, path: str | Path) -> HumanMotion:
        """Read a CSV whose header is ``t`` then ``<marker>_x, <marker>_y, <marker>_z`` for every
        marker of :data:`MARKERS` (any column order); one sample a row, t (s) strictly increasing,
        positions in the world frame (m); "nan" for a dropout."""
        path = Path(path)
        if not path.is_file():
            raise ValueError(f"path: no such file {str(path)!r}")
        with path.open(newline="") as fh:
            rows = list(csv.reader(fh))
        if not rows:
            raise ValueError(f"path: {str(path)!r} is empty")
        header = [h.strip() for h in rows[0]]
        expected = ["t"] + [f"{m}_{c}" for m in MARKERS for c in "xyz"]
        missing, unknown = [h for h in expected if h not in header], [h for h in header if h not in expected]
        if missing or unknown or len(set(header)) != len(header):
            raise ValueError(f"path: {str(path)!r}: header has missing {missing}, unknown {unknown} or repeated "
                             f"columns; expected t then <marker>_x, _y, _z for the markers {list(MARKERS)}")
        data = np.empty((len(rows) - 1, len(header)))
        for i, row in enumerate(rows[1:]):
            line = i + 2
            if len(row) != len(header):
                raise ValueError(f"path: {str(path)!r} line {line}: {len(row)} fields, the header has {len(header)}")
            try:
                data[i] = [float(x) for x in row]
            except ValueError:
                raise ValueError(f"path: {str(path)!r} line {line}: not a number in {row!r}") from None
        col = {h: k for k, h in enumerate(header)}
        t = data[:, col["t"]]
        bad = np.flatnonzero(~(np.diff(t) > 0))
        if bad.size:
            k = int(bad[0]) + 1
            raise ValueError(f"path: {str(path)!r} line {k + 2} (data row {k}): t = {t[k]} does not increase "
                             f"(previous {t[k - 1]}); t must be strictly increasing")
        return cls(t, {m: data[:, [col[f"{m}_{c}"] for c in "xyz"]] for m in MARKERS})

    @property
    def duration(self) -> float:
        """t[-1] - t[0] (s)."""
        return float(self.t[-1] - self.t[0])

    def _segment(self, t: float) -> tuple[int, float]:
        """The interpolation segment [t_k, t_k+1] of time t (s) and the weight of t_k+1 (in [0, 1])."""
        t = float(t)
        k = int(np.clip(np.searchsorted(self.t, t, side="right") - 1, 0, self.t.size - 2))
        w = float(np.clip((t - self.t[k]) / (self.t[k + 1] - self.t[k]), 0.0, 1.0))
        return k, w

    def markers_at(self, t: float) -> dict[str, np.ndarray]:
        """{marker: (3,) world position (m)} linearly interpolated at time t (s), held before t[0]
        and after t[-1]."""
        k, w = self._segment(t)
        p = (1.0 - w) * self.positions[k] + w * self.positions[k + 1]
        return dict(zip(MARKERS, p, strict=True))

    def velocities_at(self, t: float) -> dict[str, np.ndarray]:
        """{marker: (3,) velocity (m/s)}: the slope of the interpolation segment holding t (s),
        [t_k, t_k+1) with t_k <= t; zero outside [t[0], t[-1])."""
        if not (self.t[0] <= float(t) < self.t[-1]):
            return {m: np.zeros(3) for m in MARKERS}
        k, _ = self._segment(t)
        v = (self.positions[k + 1] - self.positions[k]) / (self.t[k + 1] - self.t[k])
        return dict(zip(MARKERS, v, strict=True))

    def drive(self, human: Human) -> Callable[[float], None]:
        """f(t): set human from the recording at time t (s), positions and velocities (the
        callable a simulator calls every step)."""
        if not isinstance(human, Human):
            raise ValueError(f"human must be a Human, got {human!r}")

        def f(t: float) -> None:
            human.set(self.markers_at(t), t=t, velocities=self.velocities_at(t))

        return f


def human_reach_path() -> Path:
    """The packaged recording of a person reaching past Justin's hands (made by
    ``wbc/sim/data/make_human_reach.py``)."""
    return Path(__file__).resolve().parent / "data" / "human_reach.csv"
