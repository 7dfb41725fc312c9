"""The velocity mode never gives a non-finite or unsafe velocity (issue 21, Deliver 4): non-finite
inputs refused with the argument named, non-finite intermediate results replaced by a flagged,
counted fallback, the tasks' asked rates bounded so that a target however far (1e6 m, 1e300 m)
drives no contact in either mode on Justin and TALOS (and, counter-tests, does without the bounds),
and a seeded fuzz of 2,400 calls that either raise a ValueError naming the argument or return
finite velocities."""

import re

import numpy as np
import pinocchio as pin
import pytest
import wbc.robots

from wbc.kinematic import (
    FrameTask,
    KinematicController,
    PostureTask,
    RelativeFrameTask,
    SkeletonDamper,
    SkeletonRepulsion,
    VelocityLimits,
    scenarios,
)
from wbc.kinematic.tasks import KinematicTask
from wbc.qp.solvers import Solver, SolverResult


@pytest.fixture(scope="module")
def talos():
    return wbc.robots.load("talos")


def tcp_positions(robot):
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, robot.full(robot.neutral()))
    return {name: data.oMf[robot.frame_id(arm.tcp)].translation.copy() for name, arm in robot.arms.items()}


# --- 1. non-finite and absurd inputs refused, the argument named ----------------------------------


def test_non_finite_targets_and_inputs_are_refused(justin):
    task = FrameTask(justin, "right_tcp")
    rel = RelativeFrameTask(justin, "right_tcp", "left_tcp")
    posture = PostureTask(justin)
    R = np.eye(3)
    bad_targets = [pin.SE3(R, np.array([np.nan, 0.0, 1.0])), pin.SE3(R, np.array([0.0, np.inf, 1.0])),
                   pin.SE3(np.full((3, 3), np.nan), np.zeros(3)), pin.SE3(2.0 * R, np.zeros(3)),
                   pin.SE3(np.diag([1.0, 1.0, -1.0]), np.zeros(3))]
    q_nan = np.where(np.arange(justin.nq) == 2, np.nan, justin.neutral())
    cases = [(lambda t=t: task.set_target(t), "target") for t in bad_targets]
    cases += [(lambda t=t: rel.set_target(t), "target") for t in bad_targets]
    cases += [(lambda t=t: FrameTask(justin, "right_tcp", target=t), "target") for t in bad_targets]
    cases += [(lambda t=t: RelativeFrameTask(justin, "right_tcp", "left_tcp", target=t), "target")
              for t in bad_targets]
    cases += [
        (lambda: PostureTask(justin, q_ref=q_nan), "q_ref"),
        (lambda: setattr(posture, "q_ref", q_nan), "q_ref"),
        (lambda: setattr(task, "gain", np.nan), "gain"),
        (lambda: setattr(task, "gain", 2.0), "gain"),
        (lambda: setattr(task, "position_cost", np.inf), "position_cost"),
        (lambda: setattr(posture, "cost", np.nan), "cost"),
        (lambda: KinematicController(justin, [task], dt=1e-9), r"dt must be in \[1e-06, 1\] s"),
        (lambda: KinematicController(justin, [task], dt=2.0), r"dt must be in \[1e-06, 1\] s"),
        (lambda: KinematicController(justin, [task], task_rate_bound=0.0), "task_rate_bound"),
        (lambda: KinematicController(justin, [task], task_rate_bound=np.nan), "task_rate_bound"),
        (lambda: SkeletonRepulsion(justin, d_start=0.1, d_security=0.1), r"d_security.*\[0, d_start = 0.1\)"),
        (lambda: SkeletonRepulsion(justin, d_security=-1e-3), "d_security"),
        (lambda: SkeletonRepulsion(justin, d_security=np.nan), "d_security"),
        (lambda: SkeletonRepulsion(justin, d_security="5 mm"), "d_security"),
    ]
    for make, match in cases:
        with pytest.raises(ValueError, match=match):
            make()
    # the refused targets left the tasks as they were
    assert np.all(np.isfinite(task.target.translation)) and np.all(np.isfinite(posture.q_ref))


# --- 2. non-finite intermediate results: a flagged, counted fallback -----------------------------


class Broken(KinematicTask):
    """A user's task whose error turns NaN (or its Jacobian inf) on every tick."""

    name = "broken"

    def __init__(self, robot, what: str):
        self.robot, self.what = robot, what
        self.weights = np.ones(3)
        self._A, self._e = np.zeros((3, robot.nv)), np.zeros(3)

    def residual(self, state):
        self._A[:] = 1.0
        self._e[:] = 0.1
        if self.what == "e":
            self._e[1] = np.nan
        else:
            self._A[2, 4] = np.inf
        return self._A, self._e


@pytest.mark.parametrize("what", ["e", "A"])
@pytest.mark.parametrize("mode", ["sum", "qp"])
def test_a_non_finite_task_is_dropped_flagged_and_counted(justin, mode, what):
    """The broken task is dropped for the tick (the velocity is the one without it), the fallback
    names it, and diagnostics.fallbacks counts the ticks."""
    shift = pin.SE3(np.eye(3), np.array([0.05, 0.0, 0.0]))
    good = [FrameTask(justin, "right_tcp", gain=0.01), PostureTask(justin, cost=1e-3, gain=0.01)]
    good[0].set_target(shift * good[0].target)
    ctrl = KinematicController(justin, [*good, Broken(justin, what)], mode=mode)
    q = justin.neutral()
    for k in range(3):
        v = ctrl.compute(q)
        assert np.all(np.isfinite(v))
        assert "task 'broken': residual not finite" in ctrl.diagnostics.fallback
        assert ctrl.diagnostics.fallbacks == k + 1
    expected = KinematicController(justin, good, mode=mode).compute(q)
    np.testing.assert_array_equal(v, expected)
    assert np.abs(v).max() > 1e-3  # the good tasks still act


class NaNSolver(Solver):
    """A solver that says "solved" and returns NaN."""

    name = "nan"

    def solve(self, key, H, g, C, l, u, lb, ub) -> SolverResult:
        return SolverResult(np.full(H.shape[0], np.nan), "solved", 1)


class NaNRepulsion(SkeletonRepulsion):
    """A repulsion whose velocity turns NaN (as a user's shape might)."""

    def velocity(self, state):
        super().velocity(state)
        return np.full(self.robot.nv, np.nan)


def test_a_non_finite_solver_answer_or_velocity_falls_back(justin):
    """A solver's non-finite answer counts as not solved (the clipped least-squares velocity); a
    velocity still not finite (here the repulsion's) becomes zero clipped to the limits: a joint
    beyond its limit is moved back, the others stop. Both flagged and counted."""
    tasks = [FrameTask(justin, "right_tcp", pin.SE3(np.eye(3), np.array([0.5, 0.3, 1.0])))]
    q = justin.neutral()
    q[3] = justin.upper[3] + 0.01  # one joint beyond its limit
    ctrl = KinematicController(justin, tasks, SkeletonDamper(justin, d_influence=0.15), active_set=False,
                               solver=NaNSolver(), rescue=None)
    v = ctrl.compute(q)
    assert "QP not solved" in ctrl.diagnostics.fallback and ctrl.diagnostics.fallbacks == 1
    np.testing.assert_array_equal(v, KinematicController(justin, tasks, mode="sum").compute(q))
    ctrl = KinematicController(justin, tasks, NaNRepulsion(justin))
    for k in range(2):
        v = ctrl.compute(q)
        d = ctrl.diagnostics
        assert "velocity not finite: zero velocity" in d.fallback and d.fallbacks == k + 1
    lb, ub = ctrl.limits.bounds(q, ctrl.dt)
    np.testing.assert_array_equal(v, np.clip(np.zeros(justin.nv), lb, ub))
    assert v[list(justin.q_index_of_v).index(3)] < 0.0 and np.count_nonzero(v) == 1


def test_huge_costs_are_normalised_and_overflowing_tasks_dropped(justin):
    """Weights are divided by the heaviest (when above 1): a task of cost 1e300 gives the velocity
    of the same task at cost 1. An error that overflows the normal equations (a target 1e305 m away
    at dt = 1 us with the rate bound off) drops the tasks for the tick, flagged, rather than a NaN velocity."""
    far = pin.SE3(np.eye(3), np.array([0.6, 0.0, 1.2]))
    heavy = FrameTask(justin, "right_tcp", far, position_cost=1e300, orientation_cost=1e300)
    q = justin.neutral()
    ctrl = KinematicController(justin, [heavy], mode="sum")
    np.testing.assert_allclose(ctrl.compute(q), KinematicController(justin, [FrameTask(justin, "right_tcp", far)],
                                                                    mode="sum").compute(q), rtol=1e-9, atol=1e-12)
    assert ctrl.diagnostics.fallback is None
    ctrl = KinematicController(justin, [heavy], mode="sum", task_rate_bound=None, dt=1e-6)
    heavy.set_target(pin.SE3(np.eye(3), np.array([1e305, 0.0, 0.0])))  # gain e / dt = 1e311 m/s
    v = ctrl.compute(q)
    assert np.all(np.isfinite(v)) and "not solvable" in ctrl.diagnostics.fallback
    np.testing.assert_array_equal(v, 0.0)


# --- 3. a target however far drives no contact ---------------------------------------------------


def far_run(robot, mode, distance, ticks=2000, cross=False, **bounds):
    """The right TCP's target `distance` (m) away through the left arm (with cross, the left's
    through the right arm too), the velocity experiments' stack; returns the smallest clearance,
    the fallbacks and the largest |v| / v_max."""
    ctrl = scenarios.stack(robot, mode)
    if "task_rate_bound" in bounds:
        ctrl.task_rate_bound = bounds["task_rate_bound"]
    if "d_security" in bounds:
        ctrl.avoidance.d_security = bounds["d_security"]
    tasks = {t.name: t for t in ctrl.tasks}
    p = tcp_positions(robot)
    u = (p["left"] - p["right"]) / np.linalg.norm(p["left"] - p["right"])
    tasks["right"].set_target(pin.SE3(tasks["right"].target.rotation, p["right"] + distance * u))
    if cross:
        tasks["left"].set_target(pin.SE3(tasks["left"].target.rotation, p["left"] - distance * u))
    q, worst, speed = robot.neutral(), np.inf, 0.0
    for _ in range(ticks):
        q = ctrl.step(q)
        worst = min(worst, ctrl.diagnostics.min_clearance)
        speed = max(speed, float(np.max(np.abs(ctrl.v) / ctrl.limits.v_max)))
        assert np.all(np.isfinite(ctrl.v))
    ctrl.state.update(q)
    return min(worst, float(ctrl.state.pairs.clearance.min())), ctrl.diagnostics, speed


@pytest.mark.parametrize("distance", [1e6, 1e300])
@pytest.mark.parametrize("mode", ["sum", "qp"])
@pytest.mark.parametrize("name", ["justin", "talos"])
def test_a_far_target_drives_no_contact(justin, talos, name, mode, distance):
    robot = {"justin": justin, "talos": talos}[name]
    worst, d, speed = far_run(robot, mode, distance)
    print(f"{name} {mode} target {distance:g} m: min clearance {worst:.4f} m, fallbacks {d.fallbacks}, "
          f"scaled ticks {d.scaled}, |v|/v_max {speed:.3f}")
    assert d.fallbacks == 0 and speed <= 1.0 + 1e-12
    if mode == "qp":
        assert worst > scenarios.D_SECURITY - 1e-3
    else:
        assert worst > 0.0045  # SkeletonRepulsion's d_security (5 mm), to the first-order prediction
        assert d.scaled > 0


@pytest.mark.parametrize("name", ["justin", "talos"])
def test_both_targets_far_through_the_other_arm(justin, talos, name):
    """Both arms asked through each other from 1e6 m, sum mode: the repulsion prevails."""
    worst, d, _ = far_run({"justin": justin, "talos": talos}[name], "sum", 1e6, cross=True)
    assert worst > 0.0045 and d.scaled > 0


@pytest.mark.parametrize("mode, distance, bounds", [
    ("sum", 1e6, {"task_rate_bound": None, "d_security": None}),  # the plain sum: through the arm
    ("sum", 1e6, {"d_security": None}),  # the bounded rates alone do not suffice for crossing targets
    ("qp", 1e300, {"task_rate_bound": None}),  # the unbounded cost overflows: no task, or the rows broken
])
def test_without_the_bounds_a_far_target_collides(justin, mode, distance, bounds):
    """Counter-tests: the checks above can fail."""
    worst, d, _ = far_run(justin, mode, distance, cross=bounds == {"d_security": None}, **bounds)
    print(f"{mode} {bounds}: min clearance {worst:.4f} m, fallbacks {d.fallbacks}")
    if mode == "sum":
        assert worst < 0.0
    else:  # the overflowing cost drops the tasks (fallback) or breaks the rows
        assert d.fallbacks > 0 or worst < scenarios.D_SECURITY - 1e-3


@pytest.mark.parametrize("mode", ["sum", "qp"])
def test_the_bounds_leave_the_experiments_alone(justin, mode):
    """Experiment 1's drag (the right TCP's target 0.15 m past the left TCP): no task row clipped
    (the experiments ask at most 6.4 x, the posture's on the dual Panda, under the bound of 10), the
    repulsion's priority never acts; with a bound of 1 rows are clipped (the count can fail)."""
    p = tcp_positions(justin)
    past = p["left"] + 0.15 * (p["left"] - p["right"]) / np.linalg.norm(p["left"] - p["right"])
    for bound, clipped in ((10.0, False), (1.0, True)):
        ctrl = scenarios.stack(justin, mode)
        ctrl.task_rate_bound = bound
        right = next(t for t in ctrl.tasks if t.name == "right")
        q, rows = justin.neutral(), 0
        for k in range(3000):
            s = min(max((k * ctrl.dt - 0.5) / 2.0, 0.0), 1.0)
            right.set_target(pin.SE3(right.target.rotation, p["right"] + s * (past - p["right"])))
            q = ctrl.step(q)
            rows += ctrl.diagnostics.clipped
        assert (rows > 0) == clipped and ctrl.diagnostics.fallbacks == 0
        if not clipped:
            assert ctrl.diagnostics.scaled == 0


# --- 4. fuzz: every call raises a named ValueError or returns finite velocities ------------------

VALUES = [0.0, 1e-300, 1e-9, 1e-3, 0.3, 1.0, 7.0, 1e6, 1e300, -1e300, -0.5, np.nan, np.inf, -np.inf]


def test_fuzz_velocity_mode(justin):
    rng = np.random.default_rng(2021)
    robot = justin
    neutral = robot.neutral()
    controllers = []
    for mode in ("sum", "qp"):
        for dt in (1e-6, 1e-3, 1.0):
            tasks = [FrameTask(robot, "right_tcp", orientation_cost=0.1, gain=0.01),
                     FrameTask(robot, "left_tcp", orientation_cost=0.1, gain=0.5),
                     RelativeFrameTask(robot, "right_tcp", "left_tcp", position_cost=0.0, orientation_cost=0.0),
                     PostureTask(robot, cost=1e-3, gain=0.01)]
            avoidance = SkeletonDamper(robot) if mode == "qp" else SkeletonRepulsion(robot)
            controllers.append(KinematicController(robot, tasks, avoidance, dt=dt))
    calls = raised = 0
    names = {"target": 0, "q": 0, "cost": 0, "gain": 0, "q_ref": 0, "dt": 0, "limits": 0}
    for _ in range(2400):
        ctrl = controllers[rng.integers(len(controllers))]
        right, left, rel, posture = ctrl.tasks
        what = rng.choice(["target", "q", "cost", "gain", "q_ref", "dt", "limits"])
        x = VALUES[rng.integers(len(VALUES))]
        q = neutral.copy()
        try:
            if what == "target":
                task = [right, left, rel][rng.integers(3)]
                p = task.target.translation + rng.normal(size=3) * (x if np.isfinite(x) else 1.0)
                p[rng.integers(3)] = x if rng.random() < 0.5 else p[0]
                R = pin.exp3(rng.normal(size=3) * (rng.random() * 10.0))
                task.set_target(pin.SE3(R, p))
            elif what == "q":
                idx = rng.integers(robot.nq, size=rng.integers(1, 4))
                q[idx] = x if rng.random() < 0.5 else neutral[idx] + rng.normal(size=len(idx)) * 10.0
                if rng.random() < 0.3:
                    q = np.clip(q, robot.lower - 1e3, robot.upper + 1e3) if np.all(np.isfinite(q)) else q
            elif what == "cost":
                setattr(*[(right, "position_cost"), (left, "orientation_cost"), (posture, "cost")][rng.integers(3)],
                        abs(x) if rng.random() < 0.7 else x)
            elif what == "gain":
                [right, left, posture][rng.integers(3)].gain = abs(x)
            elif what == "q_ref":
                q_ref = neutral + rng.normal(size=robot.nq)
                q_ref[rng.integers(robot.nq)] = x
                posture.q_ref = q_ref
            elif what == "dt":
                KinematicController(robot, [right], mode="sum", dt=abs(x) if rng.random() < 0.7 else x)
                calls += 1
                continue
            else:
                ctrl.limits = VelocityLimits(robot, gain=abs(x) if rng.random() < 0.5 else 0.5,
                                             velocity_scale=abs(x) if rng.random() < 0.5 else 1.0)
            v = ctrl.compute(q)
        except ValueError as err:
            raised += 1
            names[what] += 1
            arg = {"target": "target", "q": "q", "cost": "cost", "gain": "gain", "q_ref": "q_ref", "dt": "dt",
                   "limits": "gain|velocity_scale"}[what]
            assert re.search(arg, str(err)), (what, x, str(err))
            continue
        calls += 1
        assert v.shape == (robot.nv,) and np.all(np.isfinite(v)), (what, x, ctrl.diagnostics)
        assert np.all(np.abs(v) <= ctrl.limits.v_max * (1 + 1e-12)), (what, x)
    print(f"fuzz: {calls} finite velocities, {raised} named refusals {names}; "
          f"fallbacks {[c.diagnostics.fallbacks for c in controllers]}")
    assert calls >= 1000 and raised >= 200
