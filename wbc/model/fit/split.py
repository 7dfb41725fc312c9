"""The capsules of a robot, one per body, by the merge and split policy (SI units, m).

:func:`fit_capsules` gives each body of a pinocchio model (the links joined by fixed joints) one
capsule around its geometry (:mod:`wbc.model.fit.link_points`), merges tiny bodies into their parent
(swept over their joint's range), splits badly fitting bodies in up to ``max_split`` capsules, and
reports how well each capsule fits (:class:`CapsuleFit`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from wbc.checks import check_model, integer, positive, scalar
from wbc.model.fit.capsule import Capsule, _enclose, _hull_vertices, _principal_axes, enclosed_fraction, hull_volume
from wbc.model.fit.link_points import _act, _body_frame, _link_units, _Unit

SWEEP_STEP = math.pi / 16  # rad, largest step between the sampled angles of a swept revolute joint
SPLIT_GAIN = 0.75  # a split is kept when it brings the total capsule volume to <= this times the one capsule's
BISECTIONS = 7  # candidate cuts per bisection: planes across the axis, and groups of geometries along it
_UNBOUNDED = 1e6  # rad or m: a joint limit beyond this is taken as none (pinocchio's default is +-max float)
_PAIRS_EDGES = 60  # hulls of up to this many points are clipped with all point pairs as edges


@dataclass(frozen=True)
class CapsuleFit:
    """One fitted capsule of :func:`fit_capsules`.

    Args:
        name: segment name, unique: the body's link name, ``<link>_1``, ``<link>_2``... when split.
        frame: the pinocchio BODY frame (a URDF link) the capsule is expressed in.
        capsule: the capsule, in that frame's coordinates (m).
        links: the URDF links whose geometry it encloses.
        source: "collision", "visual" or "collision+visual": the geometry its points came from.
        points: number of points its enclosure was checked on.
        enclosed: fraction of those points (all mesh vertices, the polyhedron points of primitives)
            within the capsule (1e-6 m tolerance).
        volume_ratio: capsule volume / volume of the convex hull of its points (>= 1; inf if the
            hull is flat).
        note: "" or what was done: a split ("split in 2 (volume ratio 4.1 -> 1.9)": the body's total
            capsule volume over the volume of its convex hull, one capsule -> the split ones; below 1
            for a non-convex body), the tiny bodies it encloses swept over their joints.
    """

    name: str
    frame: str
    capsule: Capsule
    links: tuple[str, ...]
    source: str
    points: int
    enclosed: float
    volume_ratio: float
    note: str


@dataclass(frozen=True)
class _Part:
    """Units enclosed by one capsule, and the volume (m^3) of the convex hull of their points."""

    units: tuple[_Unit, ...]
    capsule: Capsule
    hull_volume: float

    @property
    def ratio(self) -> float:
        """Capsule volume / hull volume (inf for a flat hull)."""
        return self.capsule.volume / self.hull_volume if self.hull_volume > 0 else math.inf


def _smaller(points: np.ndarray, extent: float) -> bool:
    """Whether the largest distance between two of points (n, 3) is < extent (m)."""
    from scipy.spatial.distance import pdist  # on first use (tests/test_layers.py, OPTIONAL)
    if float(np.ptp(points, axis=0).max()) >= extent:
        return False
    return len(points) < 2 or float(pdist(points).max()) < extent


def _sweep(model: pin.Model, data: pin.Data, joint: int, parent_frame: int, frame: int
           ) -> tuple[list[pin.SE3], tuple[np.ndarray, np.ndarray, float] | None] | None:
    """Placements of joint's body frame in its parent's body frame over the joint's range (its one
    coordinate sampled from lower to upper limit), and for a revolute joint (axis point (3,), axis (3,),
    sample step, rad) to push the samples out radially; None if the joint has no finite range."""
    jm = model.joints[joint]
    lo, hi = float(model.lowerPositionLimit[jm.idx_q]), float(model.upperPositionLimit[jm.idx_q])
    q = pin.neutral(model)
    pin.computeJointJacobians(model, data, q)
    twist = pin.getJointJacobian(model, data, joint, pin.LOCAL)[:, jm.idx_v]
    revolute = np.allclose(twist[:3], 0.0) and np.isclose(np.linalg.norm(twist[3:]), 1.0)
    if revolute and not hi - lo < 2.0 * math.pi:
        lo, hi = -math.pi, math.pi
    if not (abs(lo) < _UNBOUNDED and abs(hi) < _UNBOUNDED and lo <= hi):
        return None
    n = max(9, math.ceil((hi - lo) / SWEEP_STEP) + 1) if revolute else 9
    to_parent = model.frames[parent_frame].placement.inverse()
    poses = []
    for value in np.linspace(lo, hi, n):
        q[jm.idx_q] = value
        pin.forwardKinematics(model, data, q)
        poses.append(to_parent * data.liMi[joint] * model.frames[frame].placement)
    if not revolute:
        return poses, None
    joint_in_parent = to_parent * data.liMi[joint]
    return poses, (joint_in_parent.translation, joint_in_parent.rotation @ twist[3:], (hi - lo) / (n - 1))


def _swept_unit(units: list[_Unit], poses: list[pin.SE3], axis) -> _Unit:
    """One unit enclosing units moved through poses; about a revolute axis (point, direction, step), each
    sample also pushed out radially by 1 / cos(step / 2), so that the hull contains the arcs between."""
    hull = np.vstack([_act(m, u.hull) for m in poses for u in units])
    if axis is not None:
        point, direction, step = axis
        d = hull - point
        along = (d @ direction)[:, None] * direction
        hull = np.vstack([hull, point + along + (d - along) / math.cos(step / 2)])
    raw = np.vstack([_act(m, u.raw) for m in poses for u in units])
    links = tuple(dict.fromkeys(link for u in units for link in u.links))
    return _Unit(links, frozenset().union(*(u.sources for u in units)), _hull_vertices(hull), raw)


def _merge_tiny(model: pin.Model, units: dict[int, list[_Unit]], merge_below: float) -> dict[int, list[str]]:
    """Merge (in place) the units of 1-DoF bodies whose extent is < merge_below (m) into their parent's,
    swept over their joint's range; the notes {joint: [...]} of the parents."""
    data = model.createData()
    notes: dict[int, list[str]] = {}
    for j in range(model.njoints - 1, 0, -1):
        parent, us = model.parents[j], units.get(j)
        if not us or model.joints[j].nq != 1 or _body_frame(model, parent) is None:
            continue
        if not _smaller(np.vstack([u.hull for u in us]), merge_below):
            continue
        sweep = _sweep(model, data, j, _body_frame(model, parent), _body_frame(model, j))
        if sweep is None:
            continue
        units.setdefault(parent, []).append(_swept_unit(us, *sweep))
        del units[j]
        name = model.frames[_body_frame(model, j)].name
        notes.setdefault(parent, []).append(f"encloses {name!r} swept over joint {model.names[j]!r}")
        notes[parent].extend(notes.pop(j, []))
    return notes


def _fit_part(units: tuple[_Unit, ...], directions: int, refine: bool) -> _Part:
    """The capsule of units (searched with directions axes, refined or not)."""
    hull = _hull_vertices(np.vstack([u.hull for u in units]))
    return _Part(units, _enclose(hull, hull, directions, refine), hull_volume(hull))


def _hull_edges(points: np.ndarray) -> np.ndarray:
    """Index pairs (E, 2) including every edge of the convex hull of points (n, 3)."""
    from scipy.spatial import ConvexHull, QhullError  # on first use (tests/test_layers.py, OPTIONAL)
    if len(points) > _PAIRS_EDGES:
        for options in (None, "QJ"):
            try:
                tri = ConvexHull(points, qhull_options=options).simplices
                return np.unique(np.sort(np.vstack([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [0, 2]]]), axis=1), axis=0)
            except (QhullError, ValueError):
                pass
    i, j = np.triu_indices(len(points), 1)
    return np.stack([i, j], axis=1)


def _clip(unit: _Unit, axis: np.ndarray, cut: float) -> tuple[_Unit | None, _Unit | None]:
    """unit split by the plane axis . x = cut (m) into its parts below and above (None if empty): the
    hull of each part is the unit's hull clipped by the plane."""
    t = unit.hull @ axis
    if t.max() <= cut:
        return unit, None
    if t.min() > cut:
        return None, unit
    e = _hull_edges(unit.hull)
    ta, tb = t[e[:, 0]], t[e[:, 1]]
    crossing = (ta - cut) * (tb - cut) < 0
    w = ((cut - ta[crossing]) / (tb[crossing] - ta[crossing]))[:, None]
    cap = unit.hull[e[crossing, 0]] * (1.0 - w) + unit.hull[e[crossing, 1]] * w
    below = unit.raw @ axis <= cut
    return (_Unit(unit.links, unit.sources, _hull_vertices(np.vstack([unit.hull[t <= cut], cap])), unit.raw[below]),
            _Unit(unit.links, unit.sources, _hull_vertices(np.vstack([unit.hull[t >= cut], cap])), unit.raw[~below]))


def _bisections(part: _Part) -> list[tuple[tuple[_Unit, ...], tuple[_Unit, ...]]]:
    """Candidate splits of a part in two: by planes across its capsule's axis, and by groups of its units
    ordered along that axis."""
    axis = part.capsule.b - part.capsule.a
    hull = np.vstack([u.hull for u in part.units])
    axis = axis / np.linalg.norm(axis) if part.capsule.length > 0 else _principal_axes(hull)[-1]
    t = hull @ axis
    splits = []
    for f in np.arange(1, BISECTIONS + 1) / (BISECTIONS + 1):
        pieces = [_clip(u, axis, t.min() + f * np.ptp(t)) for u in part.units]
        splits.append((tuple(p for p, _ in pieces if p is not None), tuple(p for _, p in pieces if p is not None)))
    order = sorted(part.units, key=lambda u: float((u.hull @ axis).mean()))
    cuts = np.unique(np.linspace(1, len(order) - 1, min(BISECTIONS, len(order) - 1)).round().astype(int))
    splits += [(tuple(order[:k]), tuple(order[k:])) for k in cuts if 0 < k < len(order)]
    return [s for s in splits if s[0] and s[1]]


def _best_bisection(part: _Part, directions: int) -> tuple[_Part, _Part] | None:
    """The split of part in two with the smallest total capsule volume (quick fits), None if none."""
    quick = max(directions // 4, 20)
    best, best_volume = None, math.inf
    for below, above in _bisections(part):
        pair = _fit_part(below, quick, False), _fit_part(above, quick, False)
        volume = pair[0].capsule.volume + pair[1].capsule.volume
        if volume < best_volume:
            best, best_volume = pair, volume
    return best


def _split(whole: _Part, split_above: float, max_split: int, directions: int) -> list[_Part]:
    """whole split greedily (the part and bisection that lower the total volume most, while a part's volume
    ratio is > split_above) in up to max_split parts, refitted; [whole] unless that lowers the total capsule
    volume to <= SPLIT_GAIN times whole's."""
    parts = [whole]
    while len(parts) < max_split:
        best, gain = None, 0.0
        for i, part in enumerate(parts):
            halves = _best_bisection(part, directions) if part.ratio > split_above else None
            if halves is not None and part.capsule.volume - sum(h.capsule.volume for h in halves) > gain:
                best, gain = (i, halves), part.capsule.volume - sum(h.capsule.volume for h in halves)
        if best is None:
            break
        parts[best[0]:best[0] + 1] = best[1]
    if len(parts) == 1:
        return parts
    parts = [_fit_part(p.units, directions, True) for p in parts]
    return parts if sum(p.capsule.volume for p in parts) <= SPLIT_GAIN * whole.capsule.volume else [whole]


def _source(units) -> str:
    sources = frozenset().union(*(u.sources for u in units))
    return "+".join(s for s in ("collision", "visual") if s in sources)


def _fits(frame: str, whole: _Part, parts: list[_Part], notes: list[str], taken: set[str]) -> list[CapsuleFit]:
    """The CapsuleFits of the parts of the body of frame (named frame, or frame_1, frame_2... if split, with
    "_" appended while a name is in taken; the names are added to taken)."""
    if len(parts) > 1:
        after = sum(p.capsule.volume for p in parts) / whole.hull_volume if whole.hull_volume > 0 else math.inf
        notes = [f"split in {len(parts)} (volume ratio {whole.ratio:.1f} -> {after:.1f})", *notes]
    fits = []
    for i, part in enumerate(parts):
        label = frame if len(parts) == 1 else f"{frame}_{i + 1}"
        while label in taken:
            label += "_"
        taken.add(label)
        raw = np.vstack([u.raw for u in part.units])
        links = tuple(dict.fromkeys(link for u in part.units for link in u.links))
        enclosed = enclosed_fraction(raw, part.capsule) if len(raw) else 1.0
        fits.append(CapsuleFit(label, frame, part.capsule, links, _source(part.units), len(raw), enclosed,
                               part.ratio, "; ".join(notes)))
    return fits


def fit_capsules(model: pin.Model, collision: pin.GeometryModel, visual: pin.GeometryModel | None = None, *,
                 merge_below: float = 0.03, split_above: float = 2.5, max_split: int = 3,
                 directions: int = 200) -> list[CapsuleFit]:
    """Capsules enclosing a robot's geometry, in model joint order: one per body (the links joined by
    fixed joints, with the geometry of each: collision, or visual for a link without collision geometry),
    in the body's first BODY frame; bodies without geometry get none.

    A 1-DoF body whose geometry extent (largest distance between two points) is < merge_below (m) is
    merged into its parent body: its points, moved through its joint's range (samples at most
    SWEEP_STEP apart, pushed out radially for a revolute joint so the arcs between are enclosed), are
    added to the parent's. A body whose capsule's volume ratio is > split_above is split, by planes
    across the capsule axis or by groups of its geometries, in up to max_split capsules, if that lowers
    its total capsule volume by >= 25 %. directions: see :func:`enclosing_capsule`.
    """
    check_model(model)
    for name, geometry in (("collision", collision), ("visual", visual)):
        if not (isinstance(geometry, pin.GeometryModel) or (name == "visual" and geometry is None)):
            raise ValueError(f"{name} must be a pinocchio.GeometryModel{' or None' * (name == 'visual')}, "
                             f"got {geometry!r}")
    merge_below = scalar("merge_below", merge_below)
    if not (isinstance(split_above, float) and split_above == math.inf):
        split_above = positive("split_above", split_above)
    max_split = integer("max_split", max_split, 1)
    directions = integer("directions", directions, 1)
    units = _link_units(model, collision, visual)
    notes = _merge_tiny(model, units, merge_below)
    taken = {f.name for f in model.frames if f.type == pin.FrameType.BODY}
    fits: list[CapsuleFit] = []
    for j in sorted(units):
        frame = model.frames[_body_frame(model, j)].name
        taken.discard(frame)
        whole = _fit_part(tuple(units[j]), directions, True)
        parts = _split(whole, split_above, max_split, directions)
        fits += _fits(frame, whole, parts, notes.get(j, []), taken)
    return fits
