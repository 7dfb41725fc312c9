"""The pair phase with many external capsules (wbc.External): analytic kernel against coal.

Scene A: Justin, a person of 10 capsules standing in front of it (one hand reaching near the
robot's left hand) and a static environment of 6 (a table top, a wall, a shelf post). Scene B: a
synthetic robot of 64 segments (4 chains of 16 revolute joints, pairs: all minus chain
neighbours) with 20 externals spread through its workspace. For each, random configurations
within the limits, every moving external displaced by a few millimetres before every call (its
velocity given), and in the same loop, in alternating order: ``PairEvaluator.evaluate_kinematics(X,
J)`` (endpoints, closest points of every pair, Jacobians of the pairs within their cut-off) after
pinocchio's ``computeJointJacobians`` outside the timed region, and coal's ``computeDistances`` on
the same capsules (the GeometryModel of a coal-backend PairEvaluator, placed by
``updateGeometryPlacements`` outside the timed region; distances only, no Jacobians). Then, in
the same loop, the analytic kernel's stages alone through small compiled wrappers, and a
prototype of a bounding-sphere cull in front of the closest-point stage (not in the package).
Run: .venv/bin/python benchmarks/bench_externals.py"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numba
import numpy as np
import pinocchio as pin

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import stats  # noqa: E402

import wbc  # noqa: E402
from wbc.collision.geometry import PARALLEL_EPS, POINT_EPS  # noqa: E402
from wbc.collision.kernels import closest_all, closest_params, pair_jacobians, segment_endpoints  # noqa: E402
from wbc.collision.pairs import PairEvaluator  # noqa: E402
from wbc.state.views import copy_placements, placements  # noqa: E402

D_START = 0.30  #: the d_start (m) of every pair, the paper's; also the Jacobian cut-off
GOAL_US = 100.0  #: the issue's goal for the pair phase (median, us)


def human(x: float = 1.0) -> list[wbc.External]:
    """A standing person of 10 capsules, torso axis at (x, 0) (m), facing Justin (-x); the right
    hand (the +y side) reaches over Justin's left hand, within d_start of it."""
    caps = [("head", (x, 0, 1.60), (x, 0, 1.72), 0.10), ("torso", (x, 0, 1.05), (x, 0, 1.42), 0.15),
            ("shoulders", (x, -0.20, 1.45), (x, 0.20, 1.45), 0.06), ("hips", (x, -0.12, 0.95), (x, 0.12, 0.95), 0.10),
            # the left arm hangs
            ("l_upper", (x, -0.20, 1.45), (x + 0.02, -0.23, 1.17), 0.05),
            ("l_fore", (x + 0.02, -0.23, 1.17), (x + 0.04, -0.24, 0.92), 0.045),
            ("l_hand", (x + 0.04, -0.24, 0.92), (x + 0.04, -0.24, 0.78), 0.045),
            # the right arm reaches forward, the hand above Justin's left hand
            ("r_upper", (x, 0.20, 1.45), (x, 0.26, 1.19), 0.05),
            ("r_fore", (x, 0.26, 1.19), (x - 0.22, 0.30, 1.28), 0.045),
            ("r_hand", (x - 0.22, 0.30, 1.28), (x - 0.28, 0.31, 1.36), 0.045)]
    return [wbc.External(f"human_{n}", a, b, r, d_start=D_START) for n, a, b, r in caps]


def environment() -> list[wbc.External]:
    """A static environment of 6 capsules: a table top to Justin's right (3 rods at z 0.75 m), a
    wall behind it (2 rods), a shelf post to its left."""
    caps = [("table_0", (0.30, -0.55, 0.75), (1.00, -0.55, 0.75), 0.04),
            ("table_1", (0.30, -0.75, 0.75), (1.00, -0.75, 0.75), 0.04),
            ("table_2", (0.30, -0.95, 0.75), (1.00, -0.95, 0.75), 0.04),
            ("wall_low", (-0.80, -1.50, 0.70), (-0.80, 1.50, 0.70), 0.10),
            ("wall_high", (-0.80, -1.50, 1.60), (-0.80, 1.50, 1.60), 0.10),
            ("shelf_post", (0.40, 0.95, 0.00), (0.40, 0.95, 2.00), 0.03)]
    return [wbc.External(n, a, b, r, d_start=D_START, static=True) for n, a, b, r in caps]


def scene_a() -> tuple[wbc.Robot, list[wbc.External]]:
    """Justin with the person and the environment added (16 externals)."""
    robot = wbc.robots.load("justin")
    externals = human() + environment()
    for e in externals:
        robot.add_external(e)
    return robot, externals


def synthetic_robot(chains: int = 4, links: int = 16, length: float = 0.08, radius: float = 0.025) -> wbc.Robot:
    """chains chains of links revolute joints (axes cycling x, y, z, limits +-1.2 rad, 0.3 kg
    links) standing upright on a circle of radius 0.25 m at z = 0.3 m, one capsule per link;
    pairs: all minus chain neighbours (collision-free at the neutral posture: parallel chains
    0.35 m apart, segments two links apart 0.03 m apart)."""
    model = pin.Model()
    segments = []
    axes = [pin.JointModelRX, pin.JointModelRY, pin.JointModelRZ]
    for c in range(chains):
        parent, angle = 0, 2 * np.pi * c / chains
        base = pin.SE3(pin.utils.rotate("z", angle), np.array([0.25 * np.cos(angle), 0.25 * np.sin(angle), 0.3]))
        for k in range(links):
            placement = base if k == 0 else pin.SE3(np.eye(3), np.array([0.0, 0.0, length]))
            j = model.addJoint(parent, axes[(k + c) % 3](), placement, f"c{c}_j{k}")
            model.appendBodyToJoint(j, pin.Inertia.FromCylinder(0.3, radius, length),
                                    pin.SE3(np.eye(3), np.array([0.0, 0.0, length / 2])))
            model.addFrame(pin.Frame(f"c{c}_l{k}", j, pin.SE3.Identity(), pin.FrameType.BODY))
            segments.append(wbc.Segment(f"s{c}_{k}", f"c{c}_l{k}", (0, 0, 0), (0, 0, length), radius))
            parent = j
    model.lowerPositionLimit[:] = -1.2
    model.upperPositionLimit[:] = 1.2
    model.effortLimit[:] = 10.0
    model.velocityLimit[:] = 2.0
    return wbc.Robot(model, segments, name=f"synthetic{chains * links}")


def scene_b(n_externals: int = 20, seed: int = 1) -> tuple[wbc.Robot, list[wbc.External]]:
    """The 64-segment synthetic robot and n_externals moving capsules (0.1-0.4 m long, radius
    0.03-0.08 m) at random in its workspace (0.5-1.4 m from its axis, 0.3-1.7 m high, random
    directions), each clear of the robot at the neutral posture."""
    robot = synthetic_robot()
    rng = np.random.default_rng(seed)
    sk = robot.skeleton
    data = robot.model.createData()
    pin.forwardKinematics(robot.model, data, robot.full(robot.neutral()))
    A = np.array([data.oMi[int(j)].act(a) for j, a in zip(sk.joint, sk.a_joint, strict=True)])
    B = np.array([data.oMi[int(j)].act(b) for j, b in zip(sk.joint, sk.b_joint, strict=True)])
    externals: list[wbc.External] = []
    while len(externals) < n_externals:
        rho, phi, z = rng.uniform(0.5, 1.4), rng.uniform(0, 2 * np.pi), rng.uniform(0.3, 1.7)
        centre = np.array([rho * np.cos(phi), rho * np.sin(phi), z])
        u = rng.normal(size=3)
        half = 0.5 * rng.uniform(0.1, 0.4) * u / np.linalg.norm(u)
        r = rng.uniform(0.03, 0.08)
        a, b = centre - half, centre + half
        gap = min(_segment_distance(a, b, A[s], B[s]) - r - sk.radius[s] for s in range(len(A)))
        if gap > 0.02:
            externals.append(wbc.External(f"obstacle_{len(externals)}", a, b, r, d_start=D_START))
    for e in externals:
        robot.add_external(e)
    return robot, externals


def _segment_distance(a1, a2, b1, b2) -> float:
    s, t = _closest_params(a1, a2, b1, b2)
    return float(np.linalg.norm(a1 + s * (a2 - a1) - b1 - t * (b2 - b1)))


# --- the kernel's stages alone, and the cull prototype: compiled wrappers (the kernels are
# compiled without a Python entry point) ---------------------------------------------------------

@numba.njit
def _closest_params(a1, a2, b1, b2):
    return closest_params(a1, a2, b1, b2)


@numba.njit
def _stage_endpoints(X, seg_joint, local_ends, ends):
    segment_endpoints(X, seg_joint, local_ends[0], local_ends[1], ends[0], ends[1])


@numba.njit
def _stage_closest(ends, pair_index, r_sum, points, scalars):
    closest_all(ends[0], ends[1], pair_index[0], pair_index[1], r_sum, points[0], points[1], scalars[0], scalars[1],
                scalars[2], scalars[3], points[2])


@numba.njit
def _stage_jacobians(J, support, seg_joint, pair_index, points, scalars, S_k, S_j, S_v, cutoff, jacobians, grad,
                     filled):
    pair_jacobians(J, support, seg_joint, pair_index[0], pair_index[1], points[0], points[1], points[2], S_k, S_j, S_v,
                   scalars[3], cutoff, jacobians[0], jacobians[1], grad, filled)


@numba.njit
def _culled_closest(ends, pair_index, r_sum, cutoff, sphere, pa, pb, bound):
    """The prototype: a bounding sphere per segment (centre, half length), then the exact closest
    points only for the pairs whose lower bound on the clearance,
    |c_a - c_b| - h_a - h_b - r_a - r_b, is below their cut-off; bound (pairs,) gets that lower
    bound for the others. Returns the number of pairs computed exactly."""
    A, B = ends[0], ends[1]
    for s in range(A.shape[0]):
        hx, hy, hz = 0.5 * (B[s, 0] - A[s, 0]), 0.5 * (B[s, 1] - A[s, 1]), 0.5 * (B[s, 2] - A[s, 2])
        sphere[s, 0], sphere[s, 1], sphere[s, 2] = A[s, 0] + hx, A[s, 1] + hy, A[s, 2] + hz
        sphere[s, 3] = np.sqrt(hx * hx + hy * hy + hz * hz)
    exact = 0
    for p in range(pair_index.shape[1]):
        i, j = pair_index[0, p], pair_index[1, p]
        reach = cutoff[p] + r_sum[p] + sphere[i, 3] + sphere[j, 3]
        ex, ey, ez = sphere[i, 0] - sphere[j, 0], sphere[i, 1] - sphere[j, 1], sphere[i, 2] - sphere[j, 2]
        c2 = ex * ex + ey * ey + ez * ez
        if c2 >= reach * reach:
            bound[p] = np.sqrt(c2) - reach + cutoff[p]
            continue
        exact += 1
        s, t = closest_params(A[i], B[i], A[j], B[j])
        for c in range(3):
            pa[p, c] = A[i, c] + s * (B[i, c] - A[i, c])
            pb[p, c] = A[j, c] + t * (B[j, c] - A[j, c])
        bound[p] = np.sqrt((pa[p, 0] - pb[p, 0]) ** 2 + (pa[p, 1] - pb[p, 1]) ** 2 + (pa[p, 2] - pb[p, 2]) ** 2) \
            - r_sum[p]
    return exact


@numba.njit
def _closest_params_only(ends, pair_index):
    """closest_params of every pair and nothing stored (the arithmetic without closest_all's writes)."""
    A, B = ends[0], ends[1]
    acc = 0.0
    for p in range(pair_index.shape[1]):
        i, j = pair_index[0, p], pair_index[1, p]
        s, t = closest_params(A[i], B[i], A[j], B[j])
        acc += s + t
    return acc


@numba.njit
def _support_jacobians(J, seg_joint, pair_index, points, clearance, cutoff, S_k, S_j, S_v, ptr, entries, Ja, Jb,
                       grad, filled):
    """The prototype: pair_jacobians over each segment's support only. entries[ptr[j]:ptr[j + 1]]
    are the coupling triplets whose model column supports joint j; the other columns of a pair's
    rows are never written, so they stay zero and are neither cleared nor summed."""
    pa, pb, n = points[0], points[1], points[2]
    for p in range(pair_index.shape[1]):
        ja, jb = seg_joint[pair_index[0, p]], seg_joint[pair_index[1, p]]
        if clearance[p] >= cutoff[p]:
            if filled[p]:
                Ja[p] = 0.0
                Jb[p] = 0.0
                grad[p] = 0.0
                filled[p] = False
            continue
        filled[p] = True
        for e in range(ptr[ja], ptr[ja + 1]):  # Ja is zero off a's support, Jb off b's
            col = S_j[entries[e]]
            Ja[p, 0, col], Ja[p, 1, col], Ja[p, 2, col] = 0.0, 0.0, 0.0
        for e in range(ptr[jb], ptr[jb + 1]):
            col = S_j[entries[e]]
            Jb[p, 0, col], Jb[p, 1, col], Jb[p, 2, col] = 0.0, 0.0, 0.0
        x0, x1, x2 = pa[p, 0], pa[p, 1], pa[p, 2]
        for e in range(ptr[ja], ptr[ja + 1]):
            k, col, v = S_k[entries[e]], S_j[entries[e]], S_v[entries[e]]
            wx, wy, wz = J[3, k], J[4, k], J[5, k]
            Ja[p, 0, col] += v * (J[0, k] + wy * x2 - wz * x1)
            Ja[p, 1, col] += v * (J[1, k] + wz * x0 - wx * x2)
            Ja[p, 2, col] += v * (J[2, k] + wx * x1 - wy * x0)
        x0, x1, x2 = pb[p, 0], pb[p, 1], pb[p, 2]
        for e in range(ptr[jb], ptr[jb + 1]):
            k, col, v = S_k[entries[e]], S_j[entries[e]], S_v[entries[e]]
            wx, wy, wz = J[3, k], J[4, k], J[5, k]
            Jb[p, 0, col] += v * (J[0, k] + wy * x2 - wz * x1)
            Jb[p, 1, col] += v * (J[1, k] + wz * x0 - wx * x2)
            Jb[p, 2, col] += v * (J[2, k] + wx * x1 - wy * x0)
        n0, n1, n2 = n[p, 0], n[p, 1], n[p, 2]
        for e in range(ptr[ja], ptr[ja + 1]):
            col = S_j[entries[e]]
            grad[p, col] = (n0 * (Ja[p, 0, col] - Jb[p, 0, col]) + n1 * (Ja[p, 1, col] - Jb[p, 1, col])
                            + n2 * (Ja[p, 2, col] - Jb[p, 2, col]))
        for e in range(ptr[jb], ptr[jb + 1]):
            col = S_j[entries[e]]
            grad[p, col] = (n0 * (Ja[p, 0, col] - Jb[p, 0, col]) + n1 * (Ja[p, 1, col] - Jb[p, 1, col])
                            + n2 * (Ja[p, 2, col] - Jb[p, 2, col]))


@numba.njit
def _clamped_closest(ends, pair_index, r_sum, points, scalars):
    """The prototype: closest_all with the clamped closed form of Ericson (Real-Time Collision
    Detection, sec. 5.1.9: one 2x2 solve, then at most one re-clamp) in place of closest_params'
    interior point and four edge candidates; same outputs, into points (pa, pb, normal) and scalars
    (sa, sb, d, clearance). Parallel segments take s = 0 (the same distance as the kernel, another
    witness point); no fallback normal at d = 0."""
    A, B = ends[0], ends[1]
    for p in range(pair_index.shape[1]):
        i, j = pair_index[0, p], pair_index[1, p]
        d1x, d1y, d1z = B[i, 0] - A[i, 0], B[i, 1] - A[i, 1], B[i, 2] - A[i, 2]
        d2x, d2y, d2z = B[j, 0] - A[j, 0], B[j, 1] - A[j, 1], B[j, 2] - A[j, 2]
        rx, ry, rz = A[i, 0] - A[j, 0], A[i, 1] - A[j, 1], A[i, 2] - A[j, 2]
        a = d1x * d1x + d1y * d1y + d1z * d1z
        e = d2x * d2x + d2y * d2y + d2z * d2z
        f = d2x * rx + d2y * ry + d2z * rz
        if a <= POINT_EPS and e <= POINT_EPS:
            s, t = 0.0, 0.0
        elif a <= POINT_EPS:
            s, t = 0.0, min(1.0, max(0.0, f / e))
        else:
            c = d1x * rx + d1y * ry + d1z * rz
            if e <= POINT_EPS:
                s, t = min(1.0, max(0.0, -c / a)), 0.0
            else:
                b = d1x * d2x + d1y * d2y + d1z * d2z
                denom = a * e - b * b
                s = min(1.0, max(0.0, (b * f - c * e) / denom)) if denom > PARALLEL_EPS * a * e else 0.0
                t = (b * s + f) / e
                if t < 0.0:
                    s, t = min(1.0, max(0.0, -c / a)), 0.0
                elif t > 1.0:
                    s, t = min(1.0, max(0.0, (b - c) / a)), 1.0
        ex, ey, ez = rx + s * d1x - t * d2x, ry + s * d1y - t * d2y, rz + s * d1z - t * d2z
        dist = np.sqrt(ex * ex + ey * ey + ez * ez)
        points[0, p, 0], points[0, p, 1], points[0, p, 2] = A[i, 0] + s * d1x, A[i, 1] + s * d1y, A[i, 2] + s * d1z
        points[1, p, 0], points[1, p, 1], points[1, p, 2] = A[j, 0] + t * d2x, A[j, 1] + t * d2y, A[j, 2] + t * d2z
        inv = 1.0 / dist if dist > 1e-12 else 0.0
        points[2, p, 0], points[2, p, 1], points[2, p, 2] = ex * inv, ey * inv, ez * inv
        scalars[0, p], scalars[1, p], scalars[2, p], scalars[3, p] = s, t, dist, dist - r_sum[p]


def _support_entries(robot: wbc.Robot) -> tuple[np.ndarray, np.ndarray]:
    """(ptr, entries) of :func:`_support_jacobians`: per model joint, the coupling triplets whose
    model column supports it."""
    S_k = robot.coupling_triplets[0]
    rows = [np.flatnonzero(robot.support[j][S_k]) for j in range(robot.support.shape[0])]
    ptr = np.concatenate([[0], np.cumsum([len(r) for r in rows])]).astype(np.int64)
    return ptr, np.concatenate(rows).astype(np.int64)


def _cutoffs(robot: wbc.Robot) -> np.ndarray:
    """(pairs,) each pair's d_start: its external's, else D_START."""
    sk = robot.skeleton
    own = len(sk.segments) - len(sk.externals)
    return np.array([D_START if ib < own or sk.externals[ib - own].d_start is None else sk.externals[ib - own].d_start
                     for _, ib in sk.pair_index])


def measure(name: str, robot: wbc.Robot, externals: list[wbc.External], n_configs: int = 200, repeat: int = 5,
            warmup: int = 50, seed: int = 0) -> dict:
    """The figures of one scene over n_configs * repeat calls (see the module docstring)."""
    rng = np.random.default_rng(seed)
    model, sk = robot.model, robot.skeleton
    cut = _cutoffs(robot)
    ev = PairEvaluator(robot, "analytic", jacobian_cutoff=cut)
    co = PairEvaluator(robot, "coal", jacobian_cutoff=cut)
    gmodel, gdata = co._gmodel, co._gdata
    data = model.createData()
    pin.computeJointJacobians(model, data, pin.neutral(model))
    X, viewed = placements(data, model.njoints)
    P, ns = len(sk.pairs), len(sk.segments)
    external_pair = sk.external_pairs
    moving = [e for e in externals if not e.static]
    home = np.array([[e.a, e.b] for e in moving]).reshape(-1, 2, 3)
    qs = [robot.random_configuration(rng) for _ in range(n_configs)]

    def kinematics(q_model: np.ndarray) -> None:
        pin.computeJointJacobians(model, data, q_model)
        if not viewed:
            copy_placements(data, X)

    # the scene at the neutral posture: the pairs within d_start there
    kinematics(robot.full(robot.neutral()))
    ev.evaluate_kinematics(X, data.J)
    neutral_clearance = ev.result.clearance.copy()

    sphere, pa2, pb2, bound = np.zeros((ns, 4)), np.zeros((P, 3)), np.zeros((P, 3)), np.zeros(P)
    S_k, S_j, S_v = robot.coupling_triplets
    ptr, entries = _support_entries(robot)
    points2, scalars2 = np.zeros_like(ev.points), np.zeros_like(ev.scalars)
    fns = {
        "analytic": lambda: ev.evaluate_kinematics(X, data.J),
        "coal": lambda: pin.computeDistances(gmodel, gdata),
    }
    stages = {
        "endpoints": lambda: _stage_endpoints(X, ev.seg_joint, ev.local_ends, ev.ends),
        "closest": lambda: _stage_closest(ev.ends, ev.pair_index, ev.r_sum, ev.points, ev.scalars),
        "jacobians": lambda: _stage_jacobians(data.J, robot.support, ev.seg_joint, ev.pair_index, ev.points,
                                              ev.scalars, S_k, S_j, S_v, ev.cutoff, ev.jacobians, ev.result.grad,
                                              ev.filled),
        "closest_params_only": lambda: _closest_params_only(ev.ends, ev.pair_index),
        # into the evaluator's own buffers, which it leaves as the kernel does (checked below)
        "support_jacobians": lambda: _support_jacobians(data.J, ev.seg_joint, ev.pair_index, ev.points, ev.scalars[3],
                                                        ev.cutoff, S_k, S_j, S_v, ptr, entries, ev.jacobians[0],
                                                        ev.jacobians[1], ev.result.grad, ev.filled),
        "clamped_closest": lambda: _clamped_closest(ev.ends, ev.pair_index, ev.r_sum, points2, scalars2),
        "culled_closest": lambda: _culled_closest(ev.ends, ev.pair_index, ev.r_sum, ev.cutoff, sphere, pa2, pb2, bound),
    }
    n = n_configs * repeat
    samples = {k: np.empty(n) for k in (*fns, *stages)}
    active = np.empty((n, 2))  # robot pairs, external pairs within their cut-off
    exact = np.empty(n)
    diff, cull_err, jac_err, clamp_err = 0.0, 0.0, 0.0, 0.0
    clock = time.perf_counter
    order, stage_order = list(fns), list(stages)
    for k in range(-warmup, n):
        q = qs[k % n_configs]
        step = rng.uniform(-0.005, 0.005, home.shape)  # a few mm around the home pose, a new one every call
        vel = rng.uniform(-0.05, 0.05, home.shape)
        for e, (a, b), (va, vb) in zip(moving, home + step, vel, strict=True):
            e.set(a, b, va, vb)
        kinematics(robot.full(q))
        pin.updateGeometryPlacements(model, data, gmodel, gdata)
        co._place_externals()
        times = {}
        for key in (order if k % 2 == 0 else order[::-1]):
            t0 = clock()
            fns[key]()
            times[key] = clock() - t0
        returned = {}
        # after the full call, so that each stage reads this call's inputs (each rewrites what it read
        # or its own buffers), in rotating order
        for key in stage_order[k % len(stages):] + stage_order[:k % len(stages)]:
            t0 = clock()
            returned[key] = stages[key]()
            times[key] = clock() - t0
        if k < 0:
            continue
        for key, t in times.items():
            samples[key][k] = t
        exact[k] = returned["culled_closest"]
        filled = ev.filled
        active[k] = np.count_nonzero(filled & ~external_pair), np.count_nonzero(filled & external_pair)
        if k % max(1, n // 20) == 0:  # the two backends agree, and the cull is conservative
            c = np.array([res.min_distance for res in gdata.distanceResults])
            clr = ev.result.clearance
            both = (c > 1e-6) & (clr > 1e-6)
            diff = max(diff, float(np.max(np.abs(c[both] - clr[both]), initial=0.0)))
            cull_err = max(cull_err, float(np.max(bound - clr)))
            clamp_err = max(clamp_err, float(np.max(np.abs(scalars2[2] - ev.result.d), initial=0.0)))
            ev.evaluate_kinematics(X, data.J)
            Ja2, Jb2, grad2 = np.zeros_like(ev.result.Ja), np.zeros_like(ev.result.Jb), np.zeros_like(ev.result.grad)
            _support_jacobians(data.J, ev.seg_joint, ev.pair_index, ev.points, ev.scalars[3], ev.cutoff, S_k, S_j,
                               S_v, ptr, entries, Ja2, Jb2, grad2, np.zeros(P, dtype=np.bool_))
            jac_err = max(jac_err, *(float(np.max(np.abs(x - y), initial=0.0)) for x, y in
                                     ((Ja2, ev.result.Ja), (Jb2, ev.result.Jb), (grad2, ev.result.grad))))
    out = {"scene": name, "robot": robot.name, "segments": ns, "robot_segments": ns - len(externals),
           "externals": len(externals), "moving_externals": len(moving), "pairs": P, "nv": robot.nv,
           "robot_pairs": int(P - external_pair.sum()), "external_pairs": int(external_pair.sum()),
           "configs": n_configs, "calls": n, "d_start": D_START,
           "active_neutral": int(np.count_nonzero(neutral_clearance < cut)),
           "min_clearance_neutral": float(neutral_clearance.min()),
           "active_mean": float(active.sum(1).mean()), "active_robot_mean": float(active[:, 0].mean()),
           "active_external_mean": float(active[:, 1].mean()), "active_max": int(active.sum(1).max()),
           "max_clearance_diff_m": diff, "cull_exact_mean": float(exact.mean()),
           "cull_bound_excess_m": cull_err, "support_jacobian_diff": jac_err,
           "clamped_distance_diff_m": clamp_err}
    for key in (*fns, *stages):
        st = stats(samples[key])
        st["ns_per_pair"] = st["median_us"] * 1e3 / P
        out[key] = st
    out["ratio_coal_over_analytic"] = out["coal"]["median_us"] / out["analytic"]["median_us"]
    out["goal_met"] = bool(out["analytic"]["median_us"] <= GOAL_US)
    return out


def run(n_configs: int = 500, repeat: int = 4, warmup: int = 50) -> list[dict]:
    """Scene A and scene B."""
    return [measure("A: justin + person + environment", *scene_a(), n_configs=n_configs, repeat=repeat,
                    warmup=warmup),
            measure("B: synthetic64 + 20 externals", *scene_b(), n_configs=n_configs, repeat=repeat, warmup=warmup)]


def report(results: list[dict]) -> str:
    lines = ["pair phase with externals (median, p99 per call; interleaved with coal):"]
    for r in results:
        a, c = r["analytic"], r["coal"]
        lines.append(f"  {r['scene']}: {r['pairs']} pairs ({r['robot_pairs']} robot, {r['external_pairs']} external), "
                     f"active {r['active_mean']:.1f} ({r['active_robot_mean']:.1f} robot, "
                     f"{r['active_external_mean']:.1f} external)")
        lines.append(f"    analytic {a['median_us']:.1f}, {a['p99_us']:.1f} us ({a['ns_per_pair']:.0f} ns/pair); "
                     f"coal computeDistances {c['median_us']:.1f}, {c['p99_us']:.1f} us ({c['ns_per_pair']:.0f} "
                     f"ns/pair); coal/analytic {r['ratio_coal_over_analytic']:.1f}; goal {GOAL_US:.0f} us "
                     f"{'met' if r['goal_met'] else 'not met'}")
        lines.append("    stages: " + ", ".join(f"{k} {r[k]['median_us']:.1f} us" for k in
                                                ("endpoints", "closest", "closest_params_only", "jacobians",
                                                 "support_jacobians", "clamped_closest", "culled_closest"))
                     + f"; cull leaves {r['cull_exact_mean']:.0f} of {r['pairs']} pairs exact; backends differ by "
                     f"{r['max_clearance_diff_m']:.1e} m at most")
    return "\n".join(lines)


if __name__ == "__main__":
    print(report(run()))
