"""placo's DynamicsSolver tick on the problem of bench_tick, for the ratio ours / placo.

The same Justin URDF (robots/justin/justin.urdf) is loaded in a ``placo.RobotWrapper``; placo's
tick is timed on the (q, v) states that bench_tick replays (experiments 1 and 2, sum mode), in the
same process as ours, one after the other and then interleaved in rounds (common.interleaved).
Run: .venv/bin/python benchmarks/bench_placo.py

The problem given to placo (placo 0.10.2)
-----------------------------------------
- Robot: ``placo.RobotWrapper(urdf, placo.Flags.ignore_collisions)``. placo always adds a
  floating base (``root_joint``, a free flyer): q = [xyz, quaternion xyzw, 18 joints] (25,),
  qd = [6 base velocities, 18 joints] (24,); the base stays at the identity with zero velocity.
  ``solver.mask_fbase(True)`` is placo's fixed base: the base acceleration is a hard zero and the
  6 base "torques" are free (they are the reaction of the fixed mount), not minimised or limited.
- Collision model: the URDF has no collision tags, so the wrapper's ``collision_model`` (a
  pinocchio GeometryModel, returned by reference) starts empty; ``ignore_collisions`` keeps placo
  from adding all pairs. The 8 skeleton capsules are added to it in place as
  ``coal.Capsule(radius, |b - a|)`` (coal's length is the full length) on the parent joint of the
  segment's frame, at the midpoint of a, b with the capsule's z axis along b - a, then exactly the
  19 pairs of ``robot.skeleton.pairs``. placo computes its distances from this model on every
  call (``RobotWrapper.distances`` builds a GeometryData and runs ``pinocchio.computeDistances``),
  so the in-place model is what the solver uses; the script checks it against our pair clearances.
- ``solver.dt = 1e-3`` (1 kHz, as the experiments): needed by the self-collision constraint and by
  ``solve(True)``, which integrates the state by dt.
- Gravity compensation as placo does it: torques come from the equation of motion
  tau = M(q) qdd + b(q, qd) (+ J^T f for contact forces), with qdd the QP's unknowns.
  ``solver.gravity_only = True`` makes b = g(q) (no Coriolis/centrifugal term), as our
  GravityCompensation; ``solver.damping = 0``; ``solver.torque_cost = 1e-3`` (placo's default
  weight of the soft "minimise actuated torques" objective).
- Two ``add_frame_task("left_tcp"/"right_tcp", T)`` with T their world poses at the neutral
  posture; soft, weight 1 for position and orientation; kp = FRAME_KP (1/s^2), kd < 0 (placo:
  critically damped, 2 sqrt(kp)). placo's tasks are acceleration tasks (qdd_des = kp e - kd de),
  ours are impedances (tau = J^T (K e - D de)): the gains cannot be matched one to one.
- ``add_joints_task`` towards robot.full(robot.neutral()) for all 18 URDF joints (torso_4 = 0,
  its coupled value), soft, weight POSTURE_WEIGHT, kp = POSTURE_KP: the weak posture task.
- ``enable_torque_limits(True)``: hard |tau_j| <= the URDF effort limits on the 18 joints;
  ``enable_joint_limits(True)`` and ``enable_velocity_limits(True)``: placo's joint position and
  speed limits, as our stack has its JointLimitAvoidance task and every joint's QP rows.
- ``add_avoid_self_collisions_constraint()`` configured ``"hard"``:
  ``self_collisions_trigger = 0.30`` m — a pair gets a constraint row when its distance (coal's
  min_distance, the clearance between the capsule surfaces, as our d_start) is below it, so the
  constraint activates at our d_start; ``self_collisions_margin = 0.005`` m (placo's default) —
  the clearance it defends. Per placo's source, above the margin a pair's row bounds its approach
  velocity after one tick so that it can still brake to the margin: with n the unit vector between
  the witness points and J = n^T (J_B - J_A) (point Jacobians from the joint Jacobians),
  J qd + dt (J qdd + n^T (Jdot_B - Jdot_A) qd) >= -sqrt(2 (d - margin) xdd_safe), where
  xdd_safe = 0.5 sum_k |J_k| qdd_safe_k and qdd_safe = 1 rad/s^2 per joint (placo's default);
  below the margin the row is J qdd >= xdd_safe (push apart). This is placo's hard self-collision
  constraint, not a repulsion: it changes the torque only when a velocity bound binds.
- Passive torso_4: placo has no mimic coupling in the dynamics, but its documented way for a
  passive coupled joint (placo's differential example): a hard ``add_gear_task`` with
  ``add_gear("torso_4", "torso_2", -1)`` and ``add_gear("torso_4", "torso_3", -1)``
  (qdd_4 = -(qdd_2 + qdd_3), plus kp/kd feedback on the coupling error), an internal force for it
  (``add_task_contact(gear)``, the linkage's constraint force), and a hard ``add_torque_task`` with
  tau_torso_4 = 0 (passive). That is our q4 = -(q2 + q3). ``build(..., coupled=False)`` leaves
  torso_4 an ordinary actuated joint instead (18 motors); the script reports both.

One placo tick = ``state.q = q; state.qd = qd`` (the states are mapped to placo's layout by joint
name beforehand, outside the timing: our q (17,) -> robot.full -> placo's offsets), then
``robot.update_kinematics()`` (placo: forward kinematics, joint Jacobians and their time variation,
frame placements) and ``solver.solve(True)`` (mass matrix, gravity, tasks, the distances of the
19 pairs with coal, the Jacobians of the triggered pairs, building and solving the QP with
eiquadprog, integrating the state by dt). Ours is ``ctrl.compute(q, v, t)`` in sum mode (no QP).
"""

from __future__ import annotations

import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import coal
import numpy as np
import pinocchio as pin
import placo

sys.path.insert(0, str(Path(__file__).resolve().parent))
import bench_tick  # noqa: E402
from common import interleaved, sample, stats, ticker  # noqa: E402

import wbc  # noqa: E402
from wbc.collision.pairs import PairEvaluator  # noqa: E402
from wbc.sim.scenarios import D_START, justin_stack  # noqa: E402

DT = 1e-3  #: solver dt (s), the experiments' tick
MARGIN = 0.005  #: self_collisions_margin (m), placo's default
FRAME_KP = 100.0  #: kp of the TCP frame tasks (1/s^2)
POSTURE_KP = 25.0  #: kp of the posture task (1/s^2)
POSTURE_WEIGHT = 1e-2  #: weight of the posture task (the frame tasks' is 1)
TORQUE_LIMIT_ROWS = 2  #: inequality rows per joint of the torque limits


def _capsules(robot: wbc.Robot, placo_robot: placo.RobotWrapper) -> None:
    """Put the skeleton's capsules and pairs, and nothing else, in placo's collision model (the
    URDF's own collision meshes, if it has some, are removed)."""
    model, cm = placo_robot.model, placo_robot.collision_model
    cm.removeAllCollisionPairs()
    for name in [g.name for g in cm.geometryObjects]:
        cm.removeGeometryObject(name)
    if cm.ngeoms:
        raise RuntimeError(f"placo's collision model is not empty ({cm.ngeoms} objects from the URDF)")
    for seg in robot.skeleton.segments:
        fid = model.getFrameId(seg.frame)
        frame = model.frames[fid]
        a, b = frame.placement.act(np.array(seg.a, float)), frame.placement.act(np.array(seg.b, float))
        axis = b - a
        length = float(np.linalg.norm(axis))
        if length < 1e-9:  # a sphere
            shape, R = coal.Sphere(seg.radius), np.eye(3)
        else:
            shape = coal.Capsule(seg.radius, length)
            R = pin.Quaternion.FromTwoVectors(np.array([0.0, 0.0, 1.0]), axis / length).matrix()
        cm.addGeometryObject(pin.GeometryObject(seg.name, int(frame.parentJoint), fid, pin.SE3(R, 0.5 * (a + b)),
                                                shape))
    names = robot.skeleton.names
    for p in robot.skeleton.pairs:
        cm.addCollisionPair(pin.CollisionPair(names.index(p.a), names.index(p.b)))


def reduced_urdf(robot: wbc.Robot, folder: Path) -> Path:
    """The robot's URDF with every joint its spec locks made fixed (written into folder), so that
    placo's model has the joints ours has: TALOS's legs, grippers and head, G1's legs. Only locks
    at 0 are supported (a fixed joint keeps the zero position; ValueError otherwise)."""
    lock = getattr(robot.source, "lock", None) or {}
    if any(float(x) != 0.0 for x in lock.values()):
        raise ValueError(f"reduced_urdf: robot {robot.name!r} locks joints at non-zero positions: {lock}")
    tree = ET.parse(robot.urdf_path)
    keep = set(robot.model.names)
    for joint in tree.getroot().iter("joint"):
        if joint.get("type") not in ("fixed", "floating") and joint.get("name") not in keep:
            joint.set("type", "fixed")
            for child in [c for c in joint if c.tag in ("mimic", "limit", "dynamics", "safety_controller")]:
                joint.remove(child)
    path = folder / f"{robot.name}_reduced.urdf"
    tree.write(path)
    return path


def build(robot: wbc.Robot, d_start: float = D_START, coupled: bool = True, urdf: Path | None = None):
    """(placo_robot, solver, to_placo, frame_tasks): placo's robot and DynamicsSolver for
    justin_stack's problem, to_placo(q, v) -> (q_placo (25,), qd_placo (24,)) mapping our
    independent coordinates to placo's state layout by joint name, and the TCP frame tasks by arm.
    urdf: the URDF placo loads (default the robot's; :func:`reduced_urdf` for a robot with locks)."""
    placo_robot = placo.RobotWrapper(str(robot.urdf_path if urdf is None else urdf), placo.Flags.ignore_collisions)
    _capsules(robot, placo_robot)
    joints = list(robot.model.names)[1:]  # the URDF's 18 joints, in robot.full's order
    iq = np.array([placo_robot.get_joint_offset(j) for j in joints])
    iv = np.array([placo_robot.get_joint_v_offset(j) for j in joints])
    q0, qd0 = placo_robot.state.q.copy(), placo_robot.state.qd.copy()  # identity base, zero velocity

    def to_placo(q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        qp, qdp = q0.copy(), qd0.copy()
        qp[iq] = robot.full(q)
        qdp[iv] = robot.full(v)
        return qp, qdp

    st = placo_robot.state
    st.q, st.qd = to_placo(robot.neutral(), np.zeros(robot.nv))
    placo_robot.update_kinematics()

    solver = placo.DynamicsSolver(placo_robot)
    solver.mask_fbase(True)
    solver.dt = DT
    solver.gravity_only = True
    solver.enable_torque_limits(True)
    solver.enable_joint_limits(True)
    solver.enable_velocity_limits(True)
    frame_tasks = {}
    for name, arm in robot.arms.items():
        task = frame_tasks[name] = solver.add_frame_task(arm.tcp, placo_robot.get_T_world_frame(arm.tcp))
        task.configure(arm.tcp, "soft", 1.0, 1.0)
        task.position().kp = task.orientation().kp = FRAME_KP
    posture = solver.add_joints_task()
    posture.set_joints({j: float(x) for j, x in zip(joints, robot.full(robot.neutral()), strict=True)})
    posture.configure("posture", "soft", POSTURE_WEIGHT)
    posture.kp = POSTURE_KP
    if coupled:
        gear = solver.add_gear_task()
        for cj_row, cj in ((k, j) for k, j in enumerate(joints) if j not in robot.joint_names):
            for src, coeff in zip(robot.joint_names, robot.coupling[cj_row], strict=True):
                if coeff != 0.0:
                    gear.add_gear(cj, src, float(coeff))
        gear.configure("coupling", "hard")
        solver.add_task_contact(gear)
        passive = solver.add_torque_task()
        for j in joints:
            if j not in robot.joint_names:
                passive.set_torque(j, 0.0)
        passive.configure("passive", "hard")
    collisions = solver.add_avoid_self_collisions_constraint()
    collisions.configure("self_collisions", "hard")
    collisions.self_collisions_trigger = d_start
    collisions.self_collisions_margin = MARGIN
    return placo_robot, solver, to_placo, frame_tasks


def make_tick(placo_robot: placo.RobotWrapper, solver: placo.DynamicsSolver):
    """tick((q_placo, qd_placo)) -> DynamicsSolverResult: one placo tick as timed."""
    st = placo_robot.state  # a reference to the wrapper's state
    update, solve = placo_robot.update_kinematics, solver.solve

    def tick(x):
        st.q = x[0]
        st.qd = x[1]
        update()
        return solve(True)

    return tick


def triggered(placo_robot: placo.RobotWrapper, d_start: float = D_START) -> int:
    """Pairs that placo's self-collision constraint gives a row at the robot's current state (the
    constraint's own test: RobotWrapper.distances() min_distance < self_collisions_trigger)."""
    return sum(d.min_distance < d_start for d in placo_robot.distances())


def run(states, min_ticks: int = 20000, coupled: bool = True) -> dict:
    """placo's tick timed along `states` [(q, v, t)] (our coordinates), cycled until min_ticks."""
    robot = wbc.robots.load("justin")
    placo_robot, solver, to_placo, _ = build(robot, coupled=coupled)
    pstates = [to_placo(q, v) for q, v, _ in states]
    tick = make_tick(placo_robot, solver)
    repeat = max(1, -(-min_ticks // len(pstates)))
    s = sample(tick, pstates, repeat=repeat)
    fails, nonfinite, rows, extra_rows = 0, 0, [], []
    base_rows = TORQUE_LIMIT_ROWS * (placo_robot.model.nv - 6)
    for x in pstates:
        res = tick(x)
        fails += not res.success
        nonfinite += res.success and not np.all(np.isfinite(res.tau))
    for x in pstates[::50]:
        tick(x)
        rows.append(solver.problem.n_inequalities - base_rows)
        placo_robot.state.q, placo_robot.state.qd = x  # solve(True) integrated the state: back to x
        placo_robot.update_kinematics()
        extra_rows.append(triggered(placo_robot))
    return {"coupled": coupled, **stats(s), "states": len(pstates), "failures": fails, "nonfinite": nonfinite,
            "mean_rows": float(np.mean(rows)), "max_rows": int(max(rows)),
            "rows_match_triggered": bool(rows == extra_rows)}


def report(res: dict) -> str:
    kind = "torso_4 coupled (gear + passive)" if res["coupled"] else "torso_4 free (actuated)"
    return (f"placo DynamicsSolver tick ({kind}) along experiments 1+2: median {res['median_us']:.1f} us, "
            f"p99 {res['p99_us']:.1f} us, p99.9 {res['p999_us']:.1f} us over {res['n']} ticks "
            f"(self-collision rows: mean {res['mean_rows']:.1f}, max {res['max_rows']}, "
            f"= pairs under the trigger: {res['rows_match_triggered']}; "
            f"QP failures {res['failures']}/{res['states']} states, non-finite torques {res['nonfinite']})")


def _ratio(ours: dict, theirs: dict) -> str:
    return ", ".join(f"{k[:-3]} {ours[k] / theirs[k]:.3f}" for k in ("median_us", "p99_us", "p999_us"))


def check_distances(robot: wbc.Robot, placo_robot: placo.RobotWrapper, to_placo, qs) -> float:
    """Largest |placo's collision-model distance - our clearance| (m) over the configurations qs,
    with pinocchio.computeDistances on placo's model and collision model."""
    model, cm = placo_robot.model, placo_robot.collision_model
    data, gdata = model.createData(), pin.GeometryData(cm)
    ev = PairEvaluator(robot)
    pairs = [(int(p.first), int(p.second)) for p in cm.collisionPairs]
    ours = [tuple(int(i) for i in p) for p in robot.skeleton.pair_index]
    if pairs != ours or cm.ngeoms != len(robot.skeleton.segments):
        raise RuntimeError("placo's collision model does not hold exactly the skeleton's capsules and pairs")
    err = 0.0
    for q in qs:
        qp, _ = to_placo(q, np.zeros(robot.nv))
        pin.computeDistances(model, data, cm, gdata, qp)
        d = np.array([r.min_distance for r in gdata.distanceResults])
        err = max(err, float(np.max(np.abs(d - ev.evaluate(q).clearance))))
    return err


def sanity(robot: wbc.Robot, states) -> None:
    """Printed checks (not asserted) of placo's problem against ours."""
    placo_robot, solver, to_placo, _ = build(robot)
    rng = np.random.default_rng(0)
    qs = [robot.neutral()] + [robot.random_configuration(rng) for _ in range(5)] + [s[0] for s in states[::2000]]
    err = check_distances(robot, placo_robot, to_placo, qs)
    print(f"  collision model: {placo_robot.collision_model.ngeoms} capsules, "
          f"{len(placo_robot.collision_model.collisionPairs)} pairs (ours: {len(robot.skeleton.segments)}, "
          f"{len(robot.skeleton.pairs)}); max |placo distance - our clearance| over {len(qs)} configurations "
          f"{err:.2e} m ({'ok' if err < 1e-6 else 'MISMATCH'} at 1e-6)")
    ctrl = justin_stack(robot, "sum")
    tick = ticker(ctrl)
    ours = []
    for x in states[::10]:
        tick(x)
        ours.append(len(ctrl.diagnostics.active))
    k = int(np.argmax(ours)) * 10
    q, v, t = states[k]
    tick = make_tick(placo_robot, solver)
    res = tick(to_placo(q, v))
    rows = solver.problem.n_inequalities - TORQUE_LIMIT_ROWS * (placo_robot.model.nv - 6)
    clearance = PairEvaluator(robot).evaluate(q).clearance
    print(f"  at t = {t:.3f} s of the replay (the most active pairs of ours): ours {max(ours)} pairs "
          f"active, {int(np.sum(clearance < D_START))} with clearance < d_start; placo {rows} self-collision "
          f"constraint rows; solve success {res.success}, torques finite {bool(np.all(np.isfinite(res.tau)))}")
    iv = {j: placo_robot.get_joint_v_offset(j) for j in ("torso_2", "torso_3", "torso_4")}
    tau4, gear = [], []
    for q, v, _ in states[::10]:
        res = tick(to_placo(q, v))
        if res.success:
            tau4.append(abs(res.tau[iv["torso_4"]]))
            gear.append(abs(res.qdd[iv["torso_4"]] + res.qdd[iv["torso_2"]] + res.qdd[iv["torso_3"]]))
    print(f"  coupling over {len(tau4)} solved states: max |tau_torso_4| {max(tau4):.1e} N m, "
          f"max |qdd_4 + qdd_2 + qdd_3| {max(gear):.1e} rad/s^2")
    failed = [x for x in (to_placo(q, v) for q, v, _ in states) if not tick(x).success]
    solver.enable_torque_limits(False)
    still = sum(not tick(x).success for x in failed)
    solver.enable_torque_limits(True)
    print(f"  QP failures (placo catches the QP error: success False, empty tau) on {len(failed)} of "
          f"{len(states)} states; without the torque limits {still} of them still fail")


def main(min_ticks: int = 20000, rounds: int = 10) -> None:
    robot = wbc.robots.load("justin")
    states = bench_tick.trajectory(robot, "sum")
    print(f"{len(states)} states (q, v, t) of experiments 1+2 (sum mode); placo {placo.__file__}")
    print("sanity checks:")
    sanity(robot, states)
    print("one after the other:")
    coupled = run(states, min_ticks)
    print("  " + report(coupled))
    free = run(states, min_ticks, coupled=False)
    print("  " + report(free))
    ours = bench_tick.run("sum", min_ticks, states=states)
    print("  " + bench_tick.report(ours))
    print(f"  ratio ours/placo (coupled): {_ratio(ours, coupled)}; ours/placo (free): {_ratio(ours, free)}")
    # interleaved rounds: ours, placo coupled, placo free on the same subset of states
    sub = states[::max(1, len(states) * rounds // min_ticks)] if len(states) * rounds > min_ticks else states
    ctrl = justin_stack(robot, "sum")
    p_c, p_f = build(robot), build(robot, coupled=False)
    inputs = [(q, v, t, p_c[2](q, v), p_f[2](q, v)) for q, v, t in sub]
    tick_c, tick_f = make_tick(*p_c[:2]), make_tick(*p_f[:2])
    samples = interleaved({"ours": ticker(ctrl), "placo": lambda x: tick_c(x[3]),
                           "placo_free": lambda x: tick_f(x[4])}, inputs, rounds=rounds)
    st = {k: stats(v) for k, v in samples.items()}
    print(f"interleaved, {rounds} rounds over {len(inputs)} states:")
    for k, v in st.items():
        print(f"  {k:<11} median {v['median_us']:.1f} us, p99 {v['p99_us']:.1f} us, p99.9 {v['p999_us']:.1f} us "
              f"over {v['n']} ticks")
    print(f"  ratio ours/placo (coupled): {_ratio(st['ours'], st['placo'])}; "
          f"ours/placo (free): {_ratio(st['ours'], st['placo_free'])}")


if __name__ == "__main__":
    main()
