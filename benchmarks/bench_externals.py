"""The pair phase with many external capsules (wbc.External): analytic kernel against coal.

Scene A: Justin, a person of 10 capsules standing in front of it (one hand reaching near the
robot's left hand) and a static environment of 6 (a table top, a wall, a shelf post). Scene B: a
synthetic robot of 64 segments (4 chains of 16 revolute joints, pairs: all minus chain
neighbours) with 20 externals spread through its workspace, every pair's d_start 0.30 m. Scene
"B, generated d_start": the same robot and externals, the robot's own pairs at d_start 0.10 m
(what ``wbc skeleton`` generates for real robots, see robots/*/robot.toml) and the externals'
pairs at 0.30 m. Each pair's d_start is also its Jacobian cut-off (``PairEvaluator.config.jacobian_cutoff``).
For each, random configurations within the limits, every moving external displaced by a few
millimetres before every call (its velocity given), and in the same loop, in alternating order:
``PairEvaluator.evaluate_kinematics(X, J)`` (endpoints, closest points of every pair, Jacobians
of the pairs within their cut-off) after pinocchio's ``computeJointJacobians`` outside the timed
region, and coal's ``computeDistances`` on the same capsules (the GeometryModel of a coal-backend
PairEvaluator, placed by ``updateGeometryPlacements`` outside the timed region; distances only,
no Jacobians). Then, in the same loop, the analytic kernel's stages alone through small compiled
wrappers: the closest points with the broadphase (the pairs whose bounding spheres are beyond their
cut-off certified without their exact distance, as the package does) and without it.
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
from wbc.collision.config import PairConfig  # noqa: E402
from wbc.collision.kernels import (  # noqa: E402
    closest_all,
    closest_params,
    pair_jacobians,
    point_jacobian,
    segment_endpoints,
)
from wbc.collision.layout import CLEARANCE, DISTANCE, NORMAL, PA, PB, SA, SB, SIDE_A, SIDE_B  # noqa: E402
from wbc.collision.pairs import PairEvaluator  # noqa: E402
from wbc.model.views import copy_placements, placements  # noqa: E402

D_START = 0.30  #: the d_start (m) of every pair, the paper's; also the Jacobian cut-off
D_START_GENERATED = 0.10  #: the d_start (m) `wbc skeleton` writes for a robot's own pairs (robots/*/robot.toml)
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
    segment_endpoints(X, seg_joint, local_ends[SIDE_A], local_ends[SIDE_B], ends[SIDE_A], ends[SIDE_B])


@numba.njit
def _stage_closest(ends, pair_index, r_sum, points, scalars, cull, exact, seg):
    closest_all(ends[SIDE_A], ends[SIDE_B], pair_index[SIDE_A], pair_index[SIDE_B], r_sum, points[PA], points[PB],
                scalars[SA], scalars[SB], scalars[DISTANCE], scalars[CLEARANCE], points[NORMAL], cull, exact, seg)


@numba.njit
def _stage_jacobians(J, sup_ptr, sup_kc, sup_v, sup_columns, seg_joint, pair_index, points, scalars, cutoff, jacobians,
                     grad, filled):
    pair_jacobians(J, sup_ptr, sup_kc, sup_v, sup_columns, seg_joint, pair_index[SIDE_A], pair_index[SIDE_B],
                   points[PA], points[PB], points[NORMAL], scalars[CLEARANCE], cutoff, jacobians[SIDE_A],
                   jacobians[SIDE_B], grad, filled)


@numba.njit
def _dense_jacobians(J, support, seg_joint, pair_index, points, filled, S_k, S_j, S_v, Ja, Jb, grad):
    """The check: for the pairs filled, the Jacobians over every coupling triplet (point_jacobian
    with the joint's support row), grad = n^T (Ja - Jb); zero for the others."""
    pa, pb, n = points[PA], points[PB], points[NORMAL]
    for p in range(pair_index.shape[1]):
        if not filled[p]:
            Ja[p], Jb[p], grad[p] = 0.0, 0.0, 0.0
            continue
        point_jacobian(J, support[seg_joint[pair_index[SIDE_A, p]]], pa[p], S_k, S_j, S_v, Ja[p])
        point_jacobian(J, support[seg_joint[pair_index[SIDE_B, p]]], pb[p], S_k, S_j, S_v, Jb[p])
        for col in range(grad.shape[1]):
            grad[p, col] = (n[p, 0] * (Ja[p, 0, col] - Jb[p, 0, col]) + n[p, 1] * (Ja[p, 1, col] - Jb[p, 1, col])
                            + n[p, 2] * (Ja[p, 2, col] - Jb[p, 2, col]))


def _cutoffs(robot: wbc.Robot, robot_d_start: float = D_START) -> np.ndarray:
    """(pairs,) each pair's d_start: robot_d_start for the robot's own pairs, its external's (else
    D_START) for the external pairs (``robot.skeleton.external_pairs``)."""
    out = np.full(len(robot.skeleton.pairs), float(robot_d_start))
    for p, ext in robot.skeleton.pair_externals():
        out[p] = D_START if ext.d_start is None else ext.d_start
    return out


def measure(name: str, robot: wbc.Robot, externals: list[wbc.External], n_configs: int = 200, repeat: int = 5,
            warmup: int = 50, seed: int = 0, robot_d_start: float = D_START) -> dict:
    """The figures of one scene over n_configs * repeat calls (see the module docstring); the
    robot's own pairs at robot_d_start (m), the external pairs at their externals' d_start."""
    rng = np.random.default_rng(seed)
    model, sk = robot.model, robot.skeleton
    pairs = PairConfig.from_distances(len(sk.pairs), [_cutoffs(robot, robot_d_start)])
    cut = pairs.jacobian_cutoff  # each pair's d_start
    ev = PairEvaluator(robot, "analytic", pairs)
    co = PairEvaluator(robot, "coal", pairs)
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

    # the stage without the broadphase writes buffers of its own
    points2, scalars2, exact2, seg2, no_cull = np.zeros_like(ev.points), np.zeros_like(ev.scalars), \
        np.zeros(P, dtype=np.bool_), np.zeros((ns, 9)), np.full(P, np.inf)
    S_k, S_j, S_v = robot.coupling_triplets
    fns = {
        "analytic": lambda: ev.evaluate_kinematics(X, data.J),
        "coal": lambda: pin.computeDistances(gmodel, gdata),
    }
    # each stage rewrites the evaluator's own buffers as the whole call does
    stages = {
        "endpoints": lambda: _stage_endpoints(X, ev.seg_joint, ev.local_ends, ev.ends),
        "closest": lambda: _stage_closest(ev.ends, ev.pair_index, ev.r_sum, ev.points, ev.scalars, ev.cull,
                                          ev.result.exact, ev._seg),
        "closest_full": lambda: _stage_closest(ev.ends, ev.pair_index, ev.r_sum, points2, scalars2, no_cull, exact2,
                                               seg2),
        "jacobians": lambda: _stage_jacobians(data.J, *ev.supports, ev.seg_joint, ev.pair_index, ev.points,
                                              ev.scalars, cut, ev.jacobians, ev.result.grad, ev.filled),
    }
    n = n_configs * repeat
    samples = {k: np.empty(n) for k in (*fns, *stages)}
    active = np.empty((n, 2))  # robot pairs, external pairs within their cut-off
    exact = np.empty(n)
    diff, cull_err, jac_err = 0.0, 0.0, 0.0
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
        exact[k] = np.count_nonzero(ev.result.exact)
        filled = ev.filled
        active[k] = np.count_nonzero(filled & ~external_pair), np.count_nonzero(filled & external_pair)
        if k % max(1, n // 20) == 0:  # the two backends agree on the exact pairs, the certified ones are below
            c = np.array([res.min_distance for res in gdata.distanceResults])  # coal's, and the support-only
            clr, ex = ev.result.clearance, ev.result.exact  # Jacobians are the dense ones
            both = (c > 1e-6) & (clr > 1e-6) & ex
            diff = max(diff, float(np.max(np.abs(c[both] - clr[both]), initial=0.0)))
            cull_err = max(cull_err, float(np.max(clr[~ex] - c[~ex], initial=-np.inf)))
            ev.evaluate_kinematics(X, data.J)
            Ja2, Jb2, grad2 = np.zeros_like(ev.result.Ja), np.zeros_like(ev.result.Jb), np.zeros_like(ev.result.grad)
            _dense_jacobians(data.J, robot.support, ev.seg_joint, ev.pair_index, ev.points, ev.filled, S_k, S_j, S_v,
                             Ja2, Jb2, grad2)
            jac_err = max(jac_err, *(float(np.max(np.abs(x - y), initial=0.0)) for x, y in
                                     ((Ja2, ev.result.Ja), (Jb2, ev.result.Jb), (grad2, ev.result.grad))))
    out = {"scene": name, "robot": robot.name, "segments": ns, "robot_segments": ns - len(externals),
           "externals": len(externals), "moving_externals": len(moving), "pairs": P, "nv": robot.nv,
           "robot_pairs": int(P - external_pair.sum()), "external_pairs": int(external_pair.sum()),
           "configs": n_configs, "calls": n, "d_start_robot": float(robot_d_start),
           "d_start_external": sorted({float(x) for x in cut[external_pair]}),
           "active_neutral": int(np.count_nonzero(neutral_clearance < cut)),
           "min_clearance_neutral": float(neutral_clearance.min()),
           "active_mean": float(active.sum(1).mean()), "active_robot_mean": float(active[:, 0].mean()),
           "active_external_mean": float(active[:, 1].mean()), "active_max": int(active.sum(1).max()),
           "max_clearance_diff_m": diff, "cull_exact_mean": float(exact.mean()),
           "cull_bound_excess_m": cull_err, "dense_jacobian_diff": jac_err}
    for key in (*fns, *stages):
        st = stats(samples[key])
        st["ns_per_pair"] = st["median_us"] * 1e3 / P
        out[key] = st
    out["ratio_coal_over_analytic"] = out["coal"]["median_us"] / out["analytic"]["median_us"]
    out["goal_met"] = bool(out["analytic"]["median_us"] <= GOAL_US)
    out["trajectory"] = along_trajectory(robot, moving, home, ev, co, seed=seed)
    out["trajectory_goal_met"] = bool(out["trajectory"]["analytic"]["median_us"] <= GOAL_US)
    return out


def along_trajectory(robot: wbc.Robot, moving: list[wbc.External], home: np.ndarray, ev: PairEvaluator,
                     co: PairEvaluator, ticks: int = 3000, dt: float = 1e-3, seed: int = 0) -> dict:
    """The pair phase as a 1 kHz control loop sees it: every joint on a sinusoid (0.3-0.7 Hz,
    amplitude 0.3 of its range about the neutral posture, within the limits) and every moving
    external swaying by up to 0.15 m at 0.5 Hz (velocities given), one tick after the other, so
    that the pairs within their cut-off change as they do along a motion; analytic and coal
    alternate in one loop. Returns their stats and the mean number of pairs within cut-off."""
    rng = np.random.default_rng(seed + 1)
    model = robot.model
    data = model.createData()
    pin.computeJointJacobians(model, data, pin.neutral(model))
    X, viewed = placements(data, model.njoints)
    q0 = robot.neutral()
    span = np.where(np.isfinite(robot.upper_v - robot.lower_v), robot.upper_v - robot.lower_v, 2.0)
    amp, freq, phase = 0.3 * span, rng.uniform(0.3, 0.7, robot.nv), rng.uniform(0, 2 * np.pi, robot.nv)
    sway = rng.uniform(-0.15, 0.15, home.shape)
    samples = {"analytic": np.empty(ticks), "coal": np.empty(ticks)}
    active = np.empty(ticks)
    clock = time.perf_counter
    for k in range(-100, ticks):
        t = k * dt
        q = np.clip(q0 + amp * np.sin(2 * np.pi * freq * t + phase), robot.lower, robot.upper)
        w = 2 * np.pi * 0.5
        for e, (a, b), (sa, sb) in zip(moving, home, sway, strict=True):
            e.set(a + sa * np.sin(w * t), b + sb * np.sin(w * t), sa * w * np.cos(w * t), sb * w * np.cos(w * t))
        pin.computeJointJacobians(model, data, robot.full(q))
        if not viewed:
            copy_placements(data, X)
        pin.updateGeometryPlacements(model, data, co._gmodel, co._gdata)
        co._place_externals()
        times = {}
        for key in (("analytic", "coal") if k % 2 == 0 else ("coal", "analytic")):
            t0 = clock()
            if key == "analytic":
                ev.evaluate_kinematics(X, data.J)
            else:
                pin.computeDistances(co._gmodel, co._gdata)
            times[key] = clock() - t0
        if k >= 0:
            for key, x in times.items():
                samples[key][k] = x
            active[k] = np.count_nonzero(ev.filled)
    P = len(robot.skeleton.pairs)
    out = {"ticks": ticks, "active_mean": float(active.mean())}
    for key, x in samples.items():
        st = stats(x)
        st["ns_per_pair"] = st["median_us"] * 1e3 / P
        out[key] = st
    return out


def run(n_configs: int = 500, repeat: int = 4, warmup: int = 50) -> list[dict]:
    """Scene A, scene B (d_start 0.30 m everywhere) and scene B with the generated d_start (the
    robot's pairs at 0.10 m, the externals' at 0.30 m)."""
    kw = {"n_configs": n_configs, "repeat": repeat, "warmup": warmup}
    return [measure("A: justin + person + environment", *scene_a(), **kw),
            measure("B: synthetic64 + 20 externals", *scene_b(), **kw),
            measure("B, generated d_start: synthetic64 + 20 externals, robot pairs 0.10 m", *scene_b(),
                    robot_d_start=D_START_GENERATED, **kw)]


def label(r: dict) -> str:
    """The scene's short name: "A", "B", "B, generated d_start"."""
    return r["scene"].split(":")[0]


def report(results: list[dict]) -> str:
    lines = ["pair phase with externals (median, p99 per call; interleaved with coal):"]
    for r in results:
        a, c = r["analytic"], r["coal"]
        lines.append(f"  {r['scene']}: {r['pairs']} pairs ({r['robot_pairs']} robot, {r['external_pairs']} external), "
                     f"active {r['active_mean']:.1f} ({r['active_robot_mean']:.1f} robot, "
                     f"{r['active_external_mean']:.1f} external)")
        lines.append(f"    analytic {a['median_us']:.1f}, {a['p99_us']:.1f} us ({a['ns_per_pair']:.0f} ns/pair); "
                     f"coal computeDistances {c['median_us']:.1f}, {c['p99_us']:.1f} us ({c['ns_per_pair']:.0f} "
                     f"ns/pair); coal/analytic {r['ratio_coal_over_analytic']:.2f}; goal <= {GOAL_US:.0f} us median "
                     f"{'met' if r['goal_met'] else 'not met'}")
        tr = r["trajectory"]
        lines.append(f"    along a 1 kHz trajectory: analytic {tr['analytic']['median_us']:.1f}, "
                     f"{tr['analytic']['p99_us']:.1f} us; coal {tr['coal']['median_us']:.1f}, "
                     f"{tr['coal']['p99_us']:.1f} us; active {tr['active_mean']:.1f}; goal "
                     f"{'met' if r['trajectory_goal_met'] else 'not met'}")
        lines.append("    stages: " + ", ".join(f"{k} {r[k]['median_us']:.1f}, {r[k]['p99_us']:.1f} us" for k in
                                                ("endpoints", "closest", "closest_full", "jacobians"))
                     + f"; the broadphase leaves {r['cull_exact_mean']:.0f} of {r['pairs']} pairs exact; backends "
                     f"differ by "
                     f"{r['max_clearance_diff_m']:.1e} m at most, Jacobians from the dense ones by "
                     f"{r['dense_jacobian_diff']:.1e}")
    return "\n".join(lines)


if __name__ == "__main__":
    print(report(run()))
