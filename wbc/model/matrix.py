"""The self-collision matrix by sampling, as MoveIt's setup assistant builds it: which skeleton pairs
need no checking, each with its reason and the evidence.

A pair is excluded when it is

- ``adjacent``: chain neighbours (segments on one body, or on a body and the nearest ancestor body
  that carries a segment); their capsules meet at the joint between them;
- ``neutral``: in contact at the neutral posture (MoveIt's "default" collisions);
- ``always``: in contact, or within TOUCH (1 cm) of it, in at least ``always`` (default 95 %) of the
  random configurations (capsules that meet at a joint between them hover around zero clearance);
- ``never``: never closer than NEVER_MARGIN d_start (clearance d - r_a - r_b >= 1.25 d_start) in
  any of the random configurations, so the avoidance would never act on it; the 25 % margin covers
  the configurations the samples miss (a fresh 2000 samples found "never" pairs of an earlier rule,
  without the margin, up to 4.5 cm inside d_start).

The random configurations are uniform within the joint limits (:meth:`wbc.Robot.random_configuration`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from wbc.checks import integer, numbers, positive
from wbc.geometry import closest_points
from wbc.model.robot import check_robot
from wbc.model.skeleton import Segment, _pair_list, _pair_names, build_skeleton, chain_neighbours

REASONS = ("adjacent", "neutral", "always", "never")
TOUCH = 0.01  #: clearance (m) counted as touching for the "always" rule
NEVER_MARGIN = 1.25  #: a "never" pair stays beyond this times d_start in every sample


@dataclass(frozen=True)
class Exclusion:
    """A pair left out of the skeleton, and why.

    Attributes:
        a, b: segment names.
        reason: one of REASONS; or "srdf" (an SRDF imported with ``--from-srdf`` disables every pair
            of the segments' links), or "user" (a spec excludes it, none of the sampled rules does:
            :func:`explain`).
        contacts: in how many of the samples the capsules were in contact (within TOUCH for "always").
        samples: how many random configurations were drawn.
        min_clearance: the smallest clearance d - r_a - r_b over the samples (m).
        srdf_reason: for "srdf", the SRDF's reason (MoveIt's: Adjacent, Never, Default, Always, User)
            and the file, e.g. "Never in robot.srdf".
    """

    a: str
    b: str
    reason: str
    contacts: int
    samples: int
    min_clearance: float
    srdf_reason: str = ""

    def why(self, d_start: float) -> str:
        """One line that states the reason with its evidence."""
        if self.reason == "adjacent":
            return "adjacent: chain neighbours, their capsules meet at the joint between them"
        if self.reason == "neutral":
            return f"neutral: in contact at the neutral posture and in {self.contacts} of {self.samples} samples"
        if self.reason == "always":
            return f"always: in contact or within {TOUCH:.2f} m in {self.contacts} of {self.samples} samples"
        if self.reason == "srdf":
            return (f"srdf: disabled by the SRDF ({self.srdf_reason}); sampled: in contact in {self.contacts} of "
                    f"{self.samples} samples, clearance >= {self.min_clearance:.3f} m")
        if self.reason == "user":
            return (f"user: excluded by the spec, no sampled rule excludes it (in contact in {self.contacts} of "
                    f"{self.samples} samples, clearance >= {self.min_clearance:.3f} m)")
        return (f"never: clearance >= {self.min_clearance:.3f} m >= {NEVER_MARGIN} d_start ({d_start:.3f} m) in "
                f"all {self.samples} samples")


@dataclass(frozen=True)
class PairSamples:
    """Clearances of every non-adjacent pair of segments over random configurations.

    Attributes:
        names: (pairs, 2) segment names.
        clearance: (samples, pairs) d - r_a - r_b (m).
        adjacent: the chain-neighbour pairs (segment names).
    """

    names: list[tuple[str, str]]
    clearance: np.ndarray
    adjacent: list[tuple[str, str]]


def endpoints(robot, skeleton, q: np.ndarray, data: pin.Data | None = None) -> tuple[np.ndarray, np.ndarray]:
    """World endpoints A, B (segments, 3) of a skeleton's segments at configuration q (nq,) (m)."""
    data = robot.model.createData() if data is None else data
    pin.forwardKinematics(robot.model, data, robot.full(q))
    joints = np.unique(skeleton.joint)
    R = {int(j): data.oMi[int(j)].rotation for j in joints}
    p = {int(j): data.oMi[int(j)].translation for j in joints}
    A = np.array([R[int(j)] @ a + p[int(j)] for j, a in zip(skeleton.joint, skeleton.a_joint, strict=True)])
    B = np.array([R[int(j)] @ b + p[int(j)] for j, b in zip(skeleton.joint, skeleton.b_joint, strict=True)])
    return A, B


def pair_clearance(robot, segments: Sequence[Segment], names: Sequence[tuple[str, str]], q: np.ndarray,
                   data: pin.Data | None = None) -> np.ndarray:
    """(pairs,) clearance d - r_a - r_b (m) of the named pairs of segments at configuration q (nq,).

    names: pairs of two distinct segment names (either order; chain neighbours too)."""
    check_robot(robot)
    q = robot.check_configuration(q)
    sk = build_skeleton(robot.model, segments, pairs=[])
    index = {s.name: k for k, s in enumerate(sk.segments)}
    i, j = [], []
    for k, p in enumerate(_pair_list(names, "names")):
        a, b = _pair_names(p, f"names[{k}]")
        for n in (a, b):
            if n not in index:
                raise ValueError(f"names[{k}] ({a!r}, {b!r}): unknown segment {n!r}; segments are {list(index)}")
        if a == b:
            raise ValueError(f"names[{k}] ({a!r}, {b!r}): a segment cannot be paired with itself")
        i.append(index[a])
        j.append(index[b])
    i, j = np.array(i, dtype=np.int64), np.array(j, dtype=np.int64)
    A, B = endpoints(robot, sk, q, data)
    return closest_points(A[i], B[i], A[j], B[j])[4] - sk.radius[i] - sk.radius[j]


def sample_pairs(robot, segments: Sequence[Segment], samples: int = 2000, seed: int = 0) -> PairSamples:
    """Clearances of every pair of segments that are not chain neighbours at ``samples`` random
    configurations within the limits.

    Args:
        robot: a :class:`wbc.Robot` whose model the segments are rigid on (its own pairs are not used).
        segments: the candidate segments.
        samples: number of random configurations (>= 1).
        seed: seed of the random generator (the matrix is reproducible).
    """
    check_robot(robot)
    samples = integer("samples", samples, minimum=1)
    seed = integer("seed", seed)
    sk = build_skeleton(robot.model, segments)
    names = [(p.a, p.b) for p in sk.pairs]
    neighbours = chain_neighbours(robot.model, sk.joint)
    adjacent = sorted((sk.segments[i].name, sk.segments[k].name) for i, k in (sorted(n) for n in neighbours))
    i, j = sk.pair_index.T
    r = sk.radius[i] + sk.radius[j]
    data = robot.model.createData()
    rng = np.random.default_rng(seed)
    out = np.empty((samples, len(names)))
    for k in range(samples):
        A, B = endpoints(robot, sk, robot.random_configuration(rng), data)
        out[k] = closest_points(A[i], B[i], A[j], B[j])[4] - r
    return PairSamples(names, out, adjacent)


def collision_matrix(sampled: PairSamples, neutral: np.ndarray, d_start: float,
                     always: float = 0.95) -> tuple[list[tuple[str, str]], list[Exclusion]]:
    """(pairs kept, exclusions) from sampled clearances: adjacent, neutral, always and never pairs
    are excluded (module docstring); every other pair is kept.

    Args:
        sampled: :func:`sample_pairs` output.
        neutral: (pairs,) the clearances at the neutral posture (m), :func:`pair_clearance`.
        d_start: the avoidance's activation clearance (m) for the "never" rule.
        always: the fraction of samples in contact above which a pair is "always" in contact.
    """
    if not isinstance(sampled, PairSamples):
        raise ValueError(f"sampled must be a wbc.model.matrix.PairSamples (sample_pairs' output), got "
                         f"{type(sampled).__name__}")
    d_start = positive("d_start", d_start)
    always = positive("always", always)
    if always > 1.0:
        raise ValueError(f"always must be a fraction in (0, 1], got {always!r}")
    pairs = len(sampled.names)
    neutral = numbers("neutral", neutral, f"one clearance per sampled pair ({pairs},) (m)")
    if neutral.shape != (pairs,):
        raise ValueError(f"neutral must be one clearance per sampled pair ({pairs},), got {neutral.shape}")
    if not np.all(np.isfinite(neutral)):
        raise ValueError(f"neutral must be finite clearances (m), got {neutral}")
    clearance = numbers("sampled.clearance", sampled.clearance, f"clearances of shape (samples, {pairs}) (m)")
    if clearance.ndim != 2 or clearance.shape[1] != pairs:
        raise ValueError(f"sampled.clearance must have shape (samples, {pairs}), got {clearance.shape}")
    n = clearance.shape[0]
    if n == 0:
        raise ValueError("sampled: holds no samples; draw at least one configuration (sample_pairs(samples >= 1))")
    if not np.all(np.isfinite(clearance)):
        raise ValueError(f"sampled.clearance must be finite (m), got {int((~np.isfinite(clearance)).sum())} NaN or "
                         "inf entries")
    contacts = (clearance <= 0.0).sum(axis=0)
    touching = (clearance <= TOUCH).sum(axis=0)
    lowest = clearance.min(axis=0)
    kept: list[tuple[str, str]] = []
    out = [Exclusion(a, b, "adjacent", 0, n, float("nan")) for a, b in sampled.adjacent]
    for k, (a, b) in enumerate(sampled.names):
        low = float(min(lowest[k], neutral[k]))
        if touching[k] >= always * n - 1e-9 * n:  # 0.07 * 100 is 7.000000000000001
            out.append(Exclusion(a, b, "always", int(touching[k]), n, low))
        elif neutral[k] <= 0.0:
            out.append(Exclusion(a, b, "neutral", int(contacts[k]), n, low))
        elif low >= NEVER_MARGIN * d_start:
            out.append(Exclusion(a, b, "never", 0, n, low))
        else:
            kept.append((a, b))
    return kept, out


def explain(robot, samples: int = 2000, seed: int = 0, d_start: float | None = None) -> list[Exclusion]:
    """Why each pair of the robot's segments that its skeleton does not check is left out, by the
    rules of :func:`collision_matrix` over ``samples`` random configurations and the robot's
    neutral posture at d_start (default ``robot.d_start``, else 0.10 m): adjacent, neutral, always
    or never; "user" for a pair the spec excludes that no rule does (a spec edited by hand). For a
    robot loaded from a spec, whose robot.toml keeps the reasons only as comments."""
    check_robot(robot)
    d_start = positive("d_start", robot.d_start or 0.10 if d_start is None else d_start)
    segments = robot.skeleton.segments
    sampled = sample_pairs(robot, segments, samples, seed)
    _, rules = collision_matrix(sampled, pair_clearance(robot, segments, sampled.names, robot.neutral()), d_start)
    by_pair = {frozenset((e.a, e.b)): e for e in rules}
    kept = {frozenset((p.a, p.b)) for p in robot.skeleton.pairs}
    n = sampled.clearance.shape[0]
    out = []
    for k, (a, b) in enumerate(sampled.names):
        key = frozenset((a, b))
        if key in kept:
            continue
        if key in by_pair:
            out.append(by_pair[key])
        else:
            c = sampled.clearance[:, k]
            out.append(Exclusion(a, b, "user", int((c <= 0.0).sum()), n, float(c.min())))
    return [e for e in rules if e.reason == "adjacent" and frozenset((e.a, e.b)) not in kept] + out
