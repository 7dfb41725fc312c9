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
  without the margin, up to 4.5 cm inside d_start);
- ``limited`` (opt-in: ``collision_matrix(limited=True)``, ``wbc skeleton --limited``): at most
  LIMITED_JOINTS joints apart along the kinematic chain (:func:`joints_apart`) and never closer than
  LIMITED_MARGIN (clearance >= 5 mm) in any of the random configurations nor at the neutral posture.
  The two segments' relative pose depends only on the joints between them, and with so few of them
  the samples cover their relative configurations densely, so a pair that never touches in them
  cannot touch within the joints' limits: the limits keep them apart (G1's pelvis and waist roll
  link, 1.4 cm apart at neutral; a shoulder's pitch and yaw links). Kept, such a pair inside d_start
  would only act as a spring at rest, pushing 40-52 N all the time against the tasks.

The "limited" rule only excludes pairs the other rules keep (it changes no other pair's reason).
The random configurations are uniform within the joint limits (:meth:`wbc.Robot.random_configuration`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from wbc.checks import check_model, flag, integer, numbers, positive
from wbc.geometry import closest_points
from wbc.model.robot import check_robot
from wbc.model.skeleton import Segment, _pair_list, _pair_names, build_skeleton, chain_neighbours

REASONS = ("adjacent", "neutral", "always", "never", "limited")
TOUCH = 0.01  #: clearance (m) counted as touching for the "always" rule
NEVER_MARGIN = 1.25  #: a "never" pair stays beyond this times d_start in every sample

LIMITED_JOINTS = 2
"""The "limited" rule's reach: a pair at most this many joints apart (:func:`joints_apart`) can be
excluded by it. Two joints are few enough for 2000 random samples to cover the pair's relative
configurations densely (about 45 values of each joint), and reach the pairs the repulsion held as
springs at rest on G1 and TALOS (the pelvis and the waist roll link, a shoulder's pitch and yaw
links, a hip's pitch and yaw links, the wrist links among themselves); pairs as close in the chain
that do touch in the samples (G1's torso and shoulder roll links, the arm rolled in) stay."""

LIMITED_MARGIN = 0.005
"""The "limited" rule's margin (m): its pairs' clearance is at least this in every sample and at
the neutral posture, so that the configurations between the samples, which the samples miss, are
not in contact either."""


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
        apart: for "limited", how many joints apart the segments are (:func:`joints_apart`).
    """

    a: str
    b: str
    reason: str
    contacts: int
    samples: int
    min_clearance: float
    srdf_reason: str = ""
    apart: int = 0

    def why(self, d_start: float) -> str:
        """One line that states the reason with its evidence."""
        if self.reason == "adjacent":
            return "adjacent: chain neighbours, their capsules meet at the joint between them"
        if self.reason == "neutral":
            return f"neutral: in contact at the neutral posture and in {self.contacts} of {self.samples} samples"
        if self.reason == "always":
            return f"always: in contact or within {TOUCH:.2f} m in {self.contacts} of {self.samples} samples"
        if self.reason == "limited":
            return (f"limited: {self.apart} joints apart, clearance >= {self.min_clearance:.4f} m in all "
                    f"{self.samples} samples (their joints' limits keep them apart)")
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
        apart: (pairs,) how many joints apart each pair's segments are (:func:`joints_apart`), for
            the "limited" rule; None when unknown (clearances made by hand).
    """

    names: list[tuple[str, str]]
    clearance: np.ndarray
    adjacent: list[tuple[str, str]]
    apart: np.ndarray | None = None


def joints_apart(model: pin.Model, a: int, b: int) -> int:
    """How many joints apart two bodies of the model are: the joints on the tree path between joint
    a and joint b (the joints of either one's ancestry, itself included, that are not the other's:
    the joints that move one body relative to the other), each counted by its degrees of freedom (a
    1-DoF joint once, a ball joint three times). 0 for the same body, 1 for a body and its child,
    2 for a body and its grandchild or for two children of one body."""
    check_model(model)
    for what, j in (("a", a), ("b", b)):
        if isinstance(j, bool) or not isinstance(j, int | np.integer) or not 0 <= int(j) < model.njoints:
            raise ValueError(f"{what} must be a joint index of the model in [0, {model.njoints}), got {j!r}")

    def ancestry(j: int) -> set[int]:
        out = set()
        while j > 0:
            out.add(j)
            j = model.parents[j]
        return out

    return int(sum(model.joints[j].nv for j in ancestry(int(a)) ^ ancestry(int(b))))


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
    apart = np.array([joints_apart(robot.model, int(sk.joint[x]), int(sk.joint[y])) for x, y in zip(i, j, strict=True)],
                     dtype=np.int64)
    data = robot.model.createData()
    rng = np.random.default_rng(seed)
    out = np.empty((samples, len(names)))
    for k in range(samples):
        A, B = endpoints(robot, sk, robot.random_configuration(rng), data)
        out[k] = closest_points(A[i], B[i], A[j], B[j])[4] - r
    return PairSamples(names, out, adjacent, apart)


def collision_matrix(sampled: PairSamples, neutral: np.ndarray, d_start: float, always: float = 0.95,
                     limited: bool = False, limited_joints: int = LIMITED_JOINTS,
                     limited_margin: float = LIMITED_MARGIN) -> tuple[list[tuple[str, str]], list[Exclusion]]:
    """(pairs kept, exclusions) from sampled clearances: adjacent, neutral, always and never pairs
    are excluded, and with ``limited`` the limited ones (module docstring); every other pair is kept.

    Args:
        sampled: :func:`sample_pairs` output.
        neutral: (pairs,) the clearances at the neutral posture (m), :func:`pair_clearance`.
        d_start: the avoidance's activation clearance (m) for the "never" rule.
        always: the fraction of samples in contact above which a pair is "always" in contact.
        limited: apply the "limited" rule (off by default: the matrix is then the one without it);
            needs ``sampled.apart``.
        limited_joints: the rule's reach in joints apart (>= 1; default LIMITED_JOINTS).
        limited_margin: the rule's smallest clearance (m) over the samples and the neutral (> 0;
            default LIMITED_MARGIN).
    """
    if not isinstance(sampled, PairSamples):
        raise ValueError(f"sampled must be a wbc.model.matrix.PairSamples (sample_pairs' output), got "
                         f"{type(sampled).__name__}")
    d_start = positive("d_start", d_start)
    always = positive("always", always)
    if always > 1.0:
        raise ValueError(f"always must be a fraction in (0, 1], got {always!r}")
    limited = flag("limited", limited)
    limited_joints = integer("limited_joints", limited_joints, minimum=1)
    limited_margin = positive("limited_margin", limited_margin)
    pairs = len(sampled.names)
    apart = None
    if limited:
        if sampled.apart is None:
            raise ValueError("limited: sampled.apart is None; the limited rule needs how many joints apart each pair "
                             "is (sample_pairs gives it)")
        apart = np.asarray(sampled.apart)
        if apart.shape != (pairs,) or apart.dtype.kind not in "iu":
            raise ValueError(f"sampled.apart must be one joint count per sampled pair ({pairs},), got shape "
                             f"{apart.shape} of {apart.dtype}")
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
        elif limited and apart[k] <= limited_joints and low >= limited_margin:
            out.append(Exclusion(a, b, "limited", 0, n, low, apart=int(apart[k])))
        else:
            kept.append((a, b))
    return kept, out


def explain(robot, samples: int = 2000, seed: int = 0, d_start: float | None = None,
            limited: bool = True) -> list[Exclusion]:
    """Why each pair of the robot's segments that its skeleton does not check is left out, by the
    rules of :func:`collision_matrix` over ``samples`` random configurations and the robot's
    neutral posture at d_start (default ``robot.d_start``, else 0.10 m): adjacent, neutral, always,
    never or, with ``limited`` (the default: it names a reason only for a pair the other rules
    keep, a spec generated with ``--limited`` excludes those), limited; "user" for a pair the spec
    excludes that no rule does (a spec edited by hand). For a robot loaded from a spec, whose
    robot.toml keeps the reasons only as comments."""
    check_robot(robot)
    d_start = positive("d_start", robot.d_start or 0.10 if d_start is None else d_start)
    limited = flag("limited", limited)
    segments = robot.skeleton.segments
    sampled = sample_pairs(robot, segments, samples, seed)
    _, rules = collision_matrix(sampled, pair_clearance(robot, segments, sampled.names, robot.neutral()), d_start,
                                limited=limited)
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
