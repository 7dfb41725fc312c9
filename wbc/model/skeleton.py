"""The skeleton (paper sec. II-A): segments rigid on the robot's bodies, with radii, and the pairs
that are checked for collision.

A segment is a capsule: the points within ``radius`` of the segment [a, b], with a and b given in
the coordinates of one frame of the URDF (so it moves rigidly with one body; the paper's arm
segments lie on roll axes, which do not move them). Pairs default to every pair of segments minus
the chain neighbours (segments on the same body, or on a body and its nearest ancestor body that
carries a segment) minus explicit exclusions.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from itertools import combinations
from typing import Protocol, runtime_checkable

import numpy as np
import pinocchio as pin

from wbc.geometry import POINT_EPS


class SkeletonError(ValueError):
    """A skeleton spec that does not fit its robot; the message names the offending entry."""


@runtime_checkable
class ExternalCapsule(Protocol):
    """What the model reads of a capsule that is not the robot's (:class:`wbc.External`, whose
    repulsion parameters the collision layer reads): its name, its radius (m), the robot it was
    added to (None before), its end points and their storage."""

    name: str
    radius: float
    robot: object

    @property
    def a(self) -> np.ndarray:
        """End point a (3,), world frame (m)."""

    @property
    def b(self) -> np.ndarray:
        """End point b (3,), world frame (m)."""

    def bind(self, ends: np.ndarray, velocity: np.ndarray) -> None:
        """Make ends (2, 3) and velocity (2, 3), views into the skeleton's arrays, the capsule's storage."""


@dataclass(frozen=True)
class Segment:
    """A capsule of the skeleton.

    Args:
        name: unique name.
        frame: URDF frame (link or joint name) the segment is rigid on.
        a, b: endpoints in that frame's coordinates (m), shape (3,).
        radius: capsule radius (m), > 0.
        allow_point: a == b is allowed (a sphere) only when this is set.

    A Segment is a plain record; it is validated, with errors naming its index and name, when a
    skeleton is built from it (:class:`wbc.Robot`, :func:`build_skeleton`).
    """

    name: str
    frame: str
    a: tuple[float, float, float]
    b: tuple[float, float, float]
    radius: float
    allow_point: bool = False

    @property
    def length(self) -> float:
        """Length |b - a| (m)."""
        return float(np.linalg.norm(np.subtract(self.b, self.a)))


@dataclass(frozen=True)
class Pair:
    """Two segments, by name, checked against each other."""

    a: str
    b: str


@dataclass
class Skeleton:
    """Validated segments and pairs of one robot, resolved against its pinocchio model.

    Attributes:
        segments: the segments, in spec order.
        pairs: the pairs checked, chain neighbours and exclusions removed.
        joint: (segments,) index of the model joint each segment is rigid on.
        a_joint, b_joint: (segments, 3) endpoints in that joint's frame (m).
        radius: (segments,) radii (m).
        pair_index: (pairs, 2) segment indices of each pair.
        local_ends: (2, segments, 3) = (a_joint, b_joint), one array (the pair kernels read it).
        velocity: (2, segments, 3) world velocities (m/s) of the end points of external segments
            (zero for the robot's own, whose motion the Jacobians give).
        externals: the :class:`wbc.collision.externals.External` capsules, the last segments, on
            the "universe" frame; their pairs come after the robot's own (robot segment first).
    """

    segments: list[Segment]
    pairs: list[Pair]
    joint: np.ndarray = field(repr=False)
    a_joint: np.ndarray = field(repr=False)
    b_joint: np.ndarray = field(repr=False)
    radius: np.ndarray = field(repr=False)
    pair_index: np.ndarray = field(repr=False)
    local_ends: np.ndarray = field(repr=False, default=None)
    velocity: np.ndarray = field(repr=False, default=None)
    externals: list = field(default_factory=list)

    def __post_init__(self) -> None:
        if self.local_ends is None:
            self.local_ends = np.ascontiguousarray([self.a_joint, self.b_joint]).reshape(2, -1, 3)
            self.a_joint, self.b_joint = self.local_ends
        if self.velocity is None:
            self.velocity = np.zeros_like(self.local_ends)

    @property
    def external(self) -> np.ndarray:
        """(segments,) True for the segments of external capsules."""
        out = np.zeros(len(self.segments), dtype=bool)
        out[len(self.segments) - len(self.externals):] = True
        return out

    @property
    def external_pairs(self) -> np.ndarray:
        """(pairs,) True for the pairs of a robot segment and an external capsule."""
        return self.external[self.pair_index[:, 1]] if len(self.pairs) else np.zeros(0, dtype=bool)

    def pair_externals(self) -> list[tuple[int, object]]:
        """(pair index, its :class:`wbc.collision.externals.External`) for every pair with an
        external capsule (its b side), in pair order."""
        first = len(self.segments) - len(self.externals)
        return [(int(p), self.externals[int(self.pair_index[p, 1]) - first])
                for p in np.flatnonzero(self.external_pairs)]

    @property
    def names(self) -> list[str]:
        """The segments' names, in spec order."""
        return [s.name for s in self.segments]

    def index(self, name: str) -> int:
        """Index of the segment called name."""
        try:
            return self.names.index(name)
        except ValueError:
            raise SkeletonError(f"unknown segment {name!r}; segments are {self.names}") from None

    def table(self, d: np.ndarray | None = None, clearance: np.ndarray | None = None) -> str:
        """The pair table as text, optionally with distances and clearances (m) per pair; the name
        columns are as wide as the longest name, so long URDF link names stay aligned."""
        wa = max([len(p.a) for p in self.pairs] + [len("segment a")]) + 2
        wb = max([len(p.b) for p in self.pairs] + [len("segment b")]) + 2
        wk = max(3, len(str(len(self.pairs) - 1)))
        rows = [f"{'#':>{wk}}  {'segment a':<{wa}}{'segment b':<{wb}}{'r_a+r_b':>9}"
                + (f"{'d':>9}{'clearance':>11}" if d is not None else "")]
        for k, p in enumerate(self.pairs):
            ia, ib = self.pair_index[k]
            line = f"{k:>{wk}}  {p.a:<{wa}}{p.b:<{wb}}{self.radius[ia] + self.radius[ib]:>9.3f}"
            if d is not None:
                line += f"{d[k]:>9.3f}{clearance[k]:>11.3f}"
            rows.append(line)
        return "\n".join(rows)


def _vec3(value, what: str) -> tuple[float, float, float]:
    try:
        raw = np.asarray(value)
        arr = np.asarray(raw, dtype=float)
    except (TypeError, ValueError):
        raw = arr = None
    if arr is None or raw.dtype.kind not in "iuf" or arr.shape != (3,) or not np.all(np.isfinite(arr)):
        raise SkeletonError(f"{what}: expected three finite numbers, got {value!r}")
    return tuple(float(x) for x in arr)


def _is_number(x) -> bool:
    return isinstance(x, int | float | np.integer | np.floating) and not isinstance(x, bool | np.bool_)


def _pair_names(p, what: str) -> tuple[str, str]:
    """The two segment names of a Pair or a sequence of two names."""
    if isinstance(p, Pair):
        names = (p.a, p.b)
    elif isinstance(p, str | bytes) or not isinstance(p, Sequence | np.ndarray) or len(p) != 2:
        raise SkeletonError(f"{what}: expected a Pair or two segment names, got {p!r}")
    else:
        names = tuple(p)
    if not all(isinstance(n, str) for n in names):
        raise SkeletonError(f"{what}: segment names must be strings, got {p!r}")
    return names


def _pair_list(value, what: str) -> list:
    if isinstance(value, str | bytes | Pair) or not isinstance(value, Iterable):
        raise SkeletonError(f"{what} must be a list of pairs (two segment names each), got {value!r}")
    return list(value)


def build_skeleton(model: pin.Model, segments: Sequence[Segment],
                   pairs: Iterable[Pair | tuple[str, str]] | None = None,
                   exclude: Iterable[Pair | tuple[str, str]] = ()) -> Skeleton:
    """Validate a skeleton spec against a model and resolve it to joint coordinates.

    Args:
        model: the robot's pinocchio model.
        segments: the segments.
        pairs: the pairs to check; None means every pair minus chain neighbours. Listed pairs
            must not be chain neighbours (segments on one body, or on a body and its nearest
            ancestor body that carries a segment): their capsules meet at the joint between them.
        exclude: pairs removed from the list (either order).

    A skeleton may end up with no pairs (every pair excluded, or ``pairs=[]``): the robot then
    works end to end with nothing to avoid (the avoidance task and the QP's barriers are idle).

    Raises:
        SkeletonError: naming the entry, for a segment that is not a :class:`Segment`, a name or
            frame that is not a string, an unknown frame, endpoints that are not three finite
            numbers, a radius that is not a number > 0 (a bool is not a number), an allow_point
            that is not a bool, a zero-length segment without allow_point, a duplicate name, or a
            pair that is not two segment names, names an unknown segment or one segment twice, is
            listed twice or joins chain neighbours.
    """
    if isinstance(segments, Segment) or not isinstance(segments, Iterable):
        raise SkeletonError(f"segments must be a list of wbc.Segment, got {segments!r}")
    segments = list(segments)
    if not segments:
        raise SkeletonError("skeleton has no segments")
    frame_names = [f.name for f in model.frames]
    seen: set[str] = set()
    joint = np.zeros(len(segments), dtype=np.int64)
    a_joint = np.zeros((len(segments), 3))
    b_joint = np.zeros((len(segments), 3))
    for k, seg in enumerate(segments):
        if not isinstance(seg, Segment):
            raise SkeletonError(f"segments[{k}] must be a wbc.Segment, got {seg!r}")
        where = f"segment {k} ({seg.name!r})"
        if not isinstance(seg.name, str) or not seg.name:
            raise SkeletonError(f"segment {k}: name must be a non-empty string, got {seg.name!r}")
        if seg.name in seen:
            raise SkeletonError(f"{where}: duplicate segment name")
        seen.add(seg.name)
        if not isinstance(seg.frame, str) or seg.frame not in frame_names:
            raise SkeletonError(f"{where}: unknown frame {seg.frame!r}; the model's frames are {frame_names}")
        a = np.array(_vec3(seg.a, f"{where} endpoint a"))
        b = np.array(_vec3(seg.b, f"{where} endpoint b"))
        if not (_is_number(seg.radius) and np.isfinite(seg.radius) and seg.radius > 0):
            raise SkeletonError(f"{where}: radius must be > 0 m (a number, not a bool), got {seg.radius!r}")
        if not isinstance(seg.allow_point, bool | np.bool_):
            raise SkeletonError(f"{where}: allow_point must be True or False, got {seg.allow_point!r}")
        if np.dot(b - a, b - a) <= POINT_EPS and not seg.allow_point:
            raise SkeletonError(f"{where}: zero-length segment (a == b); set allow_point=True for a sphere")
        frame = model.frames[model.getFrameId(seg.frame)]
        joint[k] = frame.parentJoint
        a_joint[k] = frame.placement.act(a)
        b_joint[k] = frame.placement.act(b)
    names = [s.name for s in segments]

    def resolve(p, what: str) -> tuple[int, int]:
        pa, pb = _pair_names(p, what)
        for n in (pa, pb):
            if n not in names:
                raise SkeletonError(f"{what} ({pa!r}, {pb!r}): unknown segment {n!r}; segments are {names}")
        if pa == pb:
            raise SkeletonError(f"{what} ({pa!r}, {pb!r}): a segment cannot be paired with itself")
        return names.index(pa), names.index(pb)

    excluded = {frozenset(resolve(p, "excluded pair")) for p in _pair_list(exclude, "exclude")}
    neighbours = chain_neighbours(model, joint)
    if pairs is None:
        candidates = [(i, j) for i, j in combinations(range(len(segments)), 2)
                      if frozenset((i, j)) not in neighbours]
    else:
        candidates = [resolve(p, f"pair {k}") for k, p in enumerate(_pair_list(pairs, "pairs"))]
        dup = {frozenset(c) for c in candidates}
        if len(dup) != len(candidates):
            raise SkeletonError("pairs: the same pair is listed twice")
        for k, (i, j) in enumerate(candidates):
            if frozenset((i, j)) in neighbours:
                how = "on the same body" if joint[i] == joint[j] else "on a body and its parent body"
                raise SkeletonError(f"pair {k} ({names[i]!r}, {names[j]!r}): chain neighbours ({how}) meet at "
                                    "their joint and would repel for ever; leave the pair out")
    chosen = [c for c in candidates if frozenset(c) not in excluded]
    return Skeleton(
        segments=segments,
        pairs=[Pair(names[i], names[j]) for i, j in chosen],
        joint=joint, a_joint=a_joint, b_joint=b_joint,
        radius=np.array([s.radius for s in segments], dtype=float),
        pair_index=np.array(chosen, dtype=np.int64).reshape(-1, 2),
    )


def chain_neighbours(model: pin.Model, joint: np.ndarray) -> set[frozenset[int]]:
    """Pairs of segment indices on the same joint, or on a joint and the nearest ancestor joint
    that carries a segment (the fixed base, joint 0, included)."""
    carriers = set(int(j) for j in joint)
    out: set[frozenset[int]] = set()
    for i, ji in enumerate(joint):
        parent = model.parents[int(ji)]
        while parent > 0 and parent not in carriers:
            parent = model.parents[parent]
        for k, jk in enumerate(joint):
            if k != i and (jk == ji or jk == parent):  # parent 0: the fixed base, when it carries a segment
                out.add(frozenset((i, k)))
    return out



def with_external(skeleton: Skeleton, model: pin.Model, external, pair_with: Sequence[str]) -> Skeleton:
    """A new skeleton: skeleton plus the external capsule (on the "universe" frame, as the last
    segment) and its pairs with the robot segments named in pair_with (robot segment first, after
    the existing pairs). Every external's end points and velocities move into the new skeleton's
    arrays (:meth:`wbc.collision.externals.External.bind`)."""
    ns = len(skeleton.segments)
    names = skeleton.names
    local_ends, velocity = np.zeros((2, ns + 1, 3)), np.zeros((2, ns + 1, 3))
    local_ends[:, :ns], velocity[:, :ns] = skeleton.local_ends, skeleton.velocity
    segment = Segment(external.name, "universe", tuple(external.a), tuple(external.b), external.radius,
                      allow_point=True)
    out = Skeleton(
        segments=[*skeleton.segments, segment],
        pairs=[*skeleton.pairs, *(Pair(n, external.name) for n in pair_with)],
        joint=np.append(skeleton.joint, model.frames[model.getFrameId("universe")].parentJoint).astype(np.int64),
        a_joint=local_ends[0], b_joint=local_ends[1],
        radius=np.append(skeleton.radius, external.radius),
        pair_index=np.vstack([skeleton.pair_index,
                              np.array([(names.index(n), ns) for n in pair_with], dtype=np.int64).reshape(-1, 2)]),
        local_ends=local_ends, velocity=velocity, externals=[*skeleton.externals, external])
    first = ns + 1 - len(out.externals)
    for k, e in enumerate(out.externals):
        e.bind(local_ends[:, first + k], velocity[:, first + k])
    return out
