"""A neutral posture: inside the joint limits, collision free, optionally with the TCPs at requested
positions, found by damped least squares on pinocchio's Jacobians.

Start at the joints' midpoints (an unbounded joint at pinocchio's neutral value); each step solves
min |W (J dq - e)|^2 + lambda^2 |dq|^2 over the rows of

- every requested TCP position (e = target - p, world, m);
- every pair whose clearance is below ``margin``: dc/dq dq = margin - c, where dc/dq =
  n^T (J_a - J_b) at the pair's witness points (the collision points of eq. 9-11), weighted 10;
then adds a pull towards the midpoints (0.05 of the way per step) in the null space of those rows,
so the posture stays in the middle of the ranges without biasing the TCPs; then scales the step to
at most MAX_STEP per joint (a joint held at a bound leaves the solve, so the others take over) and
clips q into the limits shrunk by ``limit_margin`` of each joint's range. The posture returned is
the best one met: the largest clearance up to half the margin first, then the smallest total TCP
error, so a margin out of reach never ends deeper in contact than the start.

Joints given in ``hold`` (a standing robot's legs and free base, :mod:`wbc.model.standing`) start
at their values and stay there: their velocity coordinates leave every step, and only the other
joints move the pairs apart. Joints given in ``prefer`` (a standing robot's trunk, upright) start
at their values instead of their midpoints, and the pull is towards those values.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from wbc.checks import finite, integer, scalar, vector
from wbc.geometry import closest_points
from wbc.model.matrix import endpoints
from wbc.model.robot import check_robot
from wbc.model.skeleton import Segment, build_skeleton
from wbc.model.spec import toml_key, toml_number

COLLISION_WEIGHT = 10.0
MIDPOINT_WEIGHT = 0.05
MAX_STEP = 0.1  #: the largest joint step per iteration (rad or m)


@dataclass(frozen=True)
class Neutral:
    """A posture found by :func:`find_neutral`.

    Attributes:
        q: (nq,) the configuration.
        values: {joint name: value (rad or m)} of the independent 1-DoF joints (a spec's [neutral]).
        min_clearance: the smallest clearance of the pairs at q (m), inf without pairs.
        tcp_error: {frame: distance to its requested position (m)}.
        iterations: the steps taken (the posture is the best one met along them).
        held: the joints held at given values (find_neutral's hold); values lists them too, a joint
            of several coordinates (a free base) as their list.
    """

    q: np.ndarray
    values: dict[str, float | list[float]]
    min_clearance: float
    tcp_error: dict[str, float]
    iterations: int
    held: tuple[str, ...] = ()

    def toml(self) -> str:
        """The posture as a robot.toml [neutral] table: DIGITS decimals, the held joints' values in
        full (Python's shortest repr, read back exactly: a standing robot's soles stay at z = 0)."""
        def number(j, v):
            if j not in self.held:
                return toml_number(v)
            if isinstance(v, list):
                return "[" + ", ".join(repr(float(x) + 0.0) for x in v) + "]"
            return repr(float(v) + 0.0)
        return "[neutral]\n" + "".join(f"{toml_key(j)} = {number(j, v)}\n" for j, v in self.values.items())


def _point_jacobian(robot, data: pin.Data, joint: int, p: np.ndarray) -> np.ndarray:
    """(3, nv) Jacobian of the world point p (m) fixed on joint's body, in the robot's coordinates."""
    J = pin.getJointJacobian(robot.model, data, joint, pin.LOCAL_WORLD_ALIGNED)
    r = p - data.oMi[joint].translation
    Jp = J[:3] - np.cross(r, J[3:].T).T  # v_p = v_o + w x r = v_o - r x w
    return Jp @ robot.coupling


def _solve(J: np.ndarray, e: np.ndarray, pull: np.ndarray, damping: float) -> np.ndarray:
    """Damped least squares for J dq = e, plus the pull in J's null space."""
    try:
        dq = np.linalg.solve(J.T @ J + damping ** 2 * np.eye(J.shape[1]), J.T @ e)
    except np.linalg.LinAlgError:  # damping 0 only
        raise ValueError(f"damping must be > 0 here: J^T J of the {J.shape[0]} rows of a step (targets, pairs "
                         f"below the margin; joints held at a bound leave it) is singular, got {damping!r}") from None
    return dq + pull - np.linalg.pinv(J, rcond=1e-6) @ (J @ pull)


def _blocked(robot, q: np.ndarray, dq: np.ndarray, qlo: np.ndarray, qhi: np.ndarray) -> np.ndarray:
    """(nv,) the 1-DoF joints at a bound that dq would push beyond it."""
    k = robot.q_index_of_v
    at_low = robot.limited & (q[k] <= qlo[k] + 1e-12) & (dq < 0.0)
    at_high = robot.limited & (q[k] >= qhi[k] - 1e-12) & (dq > 0.0)
    return at_low | at_high


def check_targets(targets) -> dict[str, np.ndarray]:
    """{frame: position (3,) m} of a targets mapping (None: no targets), or a ValueError naming it;
    whether the frames exist is the robot's check."""
    if targets is None:
        return {}
    if not isinstance(targets, Mapping):
        raise ValueError(f"targets must be a mapping {{frame: world position (3,) m}} or None, got {targets!r}")
    return {f: vector(f"targets[{f!r}] (m)", p, 3) for f, p in targets.items()}


def _held(robot, hold, what: str = "hold") -> dict[str, np.ndarray]:
    """{joint: its coordinates (nq_j,)} of a hold mapping {independent joint: value, or the list of the
    coordinates of a joint of several (a free base's x y z qx qy qz qw)}, checked: known joints,
    values within the limits, a unit quaternion (to 1e-6), else a ValueError naming the entry
    (what: the argument's name); "prefer" takes 1-DoF joints only."""
    if hold is None:
        return {}
    if not isinstance(hold, Mapping):
        raise ValueError(f"{what} must be a mapping {{joint: value}} or None, got {hold!r}")
    out = {}
    q = robot.neutral()
    for j, value in hold.items():
        if not isinstance(j, str) or j not in robot.joint_names:
            raise ValueError(f"{what}: {j!r} is not an independent joint of the robot; they are {robot.joint_names}")
        cols = [k for k, n in enumerate(robot.q_names) if n == j or n.startswith(f"{j}[")]
        if what == "prefer" and not robot.limited[robot.joint_index(j)]:
            raise ValueError(f"prefer: {j!r} must be a 1-DoF joint with limits")
        x = vector(f"{what}[{j!r}]", value, len(cols)) if len(cols) > 1 else np.array([finite(f"{what}[{j!r}]", value)])
        lo, hi = robot.lower[cols], robot.upper[cols]
        if not np.all((lo <= x) & (x <= hi)):
            raise ValueError(f"{what}[{j!r}]: {x.tolist()} is outside the joint's limits {lo.tolist()} to "
                             f"{hi.tolist()}")
        q[cols] = x
        out[j] = x
    if not pin.isNormalized(robot.model, robot.full(q), 1e-6):
        raise ValueError(f"{what}: a quaternion or (cos, sin) must have norm 1 (to 1e-6), got {dict(hold)!r}")
    return out


def find_neutral(robot, segments: Sequence[Segment] = (), pairs: Sequence[tuple[str, str]] = (),
                 targets: Mapping[str, Sequence[float]] | None = None, margin: float = 0.02,
                 limit_margin: float = 0.05, iterations: int = 300, damping: float = 0.05,
                 hold: Mapping[str, float | Sequence[float]] | None = None,
                 prefer: Mapping[str, float] | None = None) -> Neutral:
    """A collision-free posture within the limits (module docstring).

    Args:
        robot: the :class:`wbc.Robot` (its model, limits and coupling; its own pairs are not used).
        segments, pairs: the capsules and the pairs (segment names) to keep apart.
        targets: {frame: world position (3,) m} for TCPs, or None for the midpoints alone.
        margin: the clearance (m) every pair must reach.
        limit_margin: the fraction of each joint's range kept free at either end.
        iterations: the most steps taken.
        damping: lambda of the damped least squares; 0 (plain least squares) needs at least as many
            rows (3 per target, 1 per pair) as the robot has velocity coordinates.
        hold: {joint: value (rad or m), or the list of a joint's coordinates (a free base's x y z qx
            qy qz qw)}: joints held at these values (module docstring), or None.
        prefer: {1-DoF joint: value (rad or m)}: joints that start at, and are pulled towards, these
            values instead of their midpoints, or None.
    """
    check_robot(robot)
    margin = scalar("margin", margin)
    limit_margin = scalar("limit_margin", limit_margin)
    if limit_margin >= 0.5:
        raise ValueError(f"limit_margin must be a fraction of the range in [0, 0.5), got {limit_margin!r}")
    iterations = integer("iterations", iterations)
    damping = scalar("damping", damping)
    goal = check_targets(targets)
    held = _held(robot, hold)
    preferred = _held(robot, prefer, "prefer")
    if set(preferred) & set(held):
        raise ValueError(f"prefer and hold both name {sorted(set(preferred) & set(held))}: a joint is held or "
                         "preferred, not both")
    frames = [f.name for f in robot.model.frames]
    unknown = [f for f in goal if f not in frames]
    if unknown:
        raise ValueError(f"targets: unknown frames {unknown}; frames are {frames}")
    fids = {f: robot.frame_id(f) for f in goal}
    if not segments and pairs is not None and not (isinstance(pairs, Sequence) and not isinstance(pairs, str)
                                                   and len(pairs) == 0):
        raise ValueError(f"pairs must be empty without segments (pairs name segments), got {pairs!r}; pass the "
                         "segments too")
    sk = build_skeleton(robot.model, segments, pairs) if segments else None
    idx = sk.pair_index if sk is not None else np.zeros((0, 2), dtype=np.int64)
    rows = 3 * len(goal) + len(idx)
    if damping == 0.0 and 0 < rows < robot.nv:
        raise ValueError(f"damping must be > 0 with fewer task rows ({rows}: 3 per target, 1 per pair) than the "
                         f"robot's {robot.nv} velocity coordinates (J^T J is singular), got {damping!r}")
    lo_q, hi_q = robot.lower, robot.upper
    bounded = np.isfinite(lo_q) & np.isfinite(hi_q)
    width = np.where(bounded, hi_q - lo_q, 0.0)
    qlo = np.where(bounded, lo_q + limit_margin * width, -np.inf)
    qhi = np.where(bounded, hi_q - limit_margin * width, np.inf)
    q = robot.neutral()
    mid = q.copy()
    mid[bounded] = 0.5 * (lo_q[bounded] + hi_q[bounded])
    hq = np.array([k for j in held for k, n in enumerate(robot.q_names) if n == j or n.startswith(f"{j}[")],
                  dtype=np.int64)
    hx = np.concatenate(list(held.values())) if held else np.zeros(0)
    hv = np.zeros(robot.nv, dtype=bool)  # the held joints' velocity coordinates
    for j in held:
        hv[robot.joint_dofs(j)] = True
    mid[hq] = qlo[hq] = qhi[hq] = hx
    for j, x in preferred.items():
        k = robot.q_index_of_v[robot.joint_index(j)]
        mid[k] = np.clip(x[0], qlo[k], qhi[k])
    q = mid.copy()
    data = robot.model.createData()

    def evaluate(q):
        if sk is None or not len(idx):
            return None, np.zeros(0)
        A, B = endpoints(robot, sk, q, data)
        i, j = idx.T
        pa, pb, _, _, d = closest_points(A[i], B[i], A[j], B[j])
        return (pa, pb, d), d - sk.radius[i] - sk.radius[j]

    steps, best, best_q = 0, None, q
    while True:
        witness, c = evaluate(q)
        pin.computeJointJacobians(robot.model, data, robot.full(q))
        pin.updateFramePlacements(robot.model, data)
        rows, rhs = [], []
        err = {f: float(np.linalg.norm(p - data.oMf[fids[f]].translation)) for f, p in goal.items()}
        # a pair held just under the margin by its own row counts as clear: half the margin is enough
        score = (min(float(c.min()), 0.5 * margin) if c.size else margin, -sum(err.values()))
        if best is None or score > best:
            best, best_q = score, q
        if steps >= iterations:
            break
        for f, p in goal.items():
            e = p - data.oMf[fids[f]].translation
            J = pin.getFrameJacobian(robot.model, data, fids[f], pin.LOCAL_WORLD_ALIGNED)[:3] @ robot.coupling
            rows.append(J)
            rhs.append(np.clip(e, -0.1, 0.1))
        low = np.flatnonzero(c < margin)
        for k in low:
            pa, pb, d = witness[0][k], witness[1][k], witness[2][k]
            n = (pa - pb) / d if d > 1e-9 else np.array([0.0, 0.0, 1.0])
            ia, ib = idx[k]
            g = n @ (_point_jacobian(robot, data, int(sk.joint[ia]), pa)
                     - _point_jacobian(robot, data, int(sk.joint[ib]), pb))
            rows.append(COLLISION_WEIGHT * g[None])
            rhs.append(COLLISION_WEIGHT * np.array([min(margin - c[k], 0.05)]))
        if not low.size and all(e < 1e-3 for e in err.values()):
            break
        steps += 1
        pull = MIDPOINT_WEIGHT * robot.difference(q, mid)
        pull[hv] = 0.0
        if rows:
            J, e = np.vstack(rows), np.concatenate(rhs)
            J[:, hv] = 0.0
            dq = _solve(J, e, pull, damping)
            blocked = _blocked(robot, q, dq, qlo, qhi)
            if blocked.any():  # a joint held at its bound: the others take over its share
                J[:, blocked] = 0.0
                pull = np.where(blocked, 0.0, pull)
                dq = _solve(J, e, pull, damping)
        else:
            dq = pull
        dq *= min(1.0, MAX_STEP / max(float(np.abs(dq).max()), 1e-12))
        q = robot.integrate(q, dq)
        q = np.clip(q, qlo, qhi)  # coordinates without limits have infinite bounds
        q[hq] = hx  # exactly: integrate may round a held free base's pose
    q = best_q
    witness, c = evaluate(q)
    pin.framesForwardKinematics(robot.model, data, robot.full(q))
    err = {f: float(np.linalg.norm(p - data.oMf[fids[f]].translation)) for f, p in goal.items()}
    values = {}
    for jname in robot.joint_names:
        jid = robot.model.getJointId(jname)
        if robot.model.joints[jid].nq == 1 and robot.model.joints[jid].nv == 1:
            k = robot.joint_index(jname)
            values[jname] = float(q[robot.q_index_of_v[k]])
        elif jname in held:
            values[jname] = [float(x) for x in held[jname]]
    return Neutral(q, values, float(c.min()) if c.size else float("inf"), err, steps, tuple(held))
