"""wbc.qp.active_set against an independent solver: on random convex QPs of the velocity
QP's shape (x = (v, s), damper rows G v + s >= l, a box on v, s >= 0) the KKT point of the right
active set is DAQP's optimum, a wrong guess is repaired or given up but never
answers with anything else, and in the controller the answers with and without the guesses agree
tick by tick on a trajectory that drags one arm through the other."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import wbc
from wbc.kinematic import KinematicController
from wbc.kinematic import scenarios as ik
from wbc.linalg import cholesky, solve_spd
from wbc.qp import active_set as AS
from wbc.qp.solvers.daqp import DAQP

QP = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def random_qp(rng, nv=7, m=5):
    """H (n, n) positive definite (slack weight 1e4), g, C (m, n) with the slack column, l, u,
    lb, ub: a problem of the controller's shape whose least-squares point violates some rows."""
    A = rng.normal(size=(nv + 3, nv))
    H = np.zeros((nv + 1, nv + 1))
    H[:nv, :nv] = A.T @ A + 1e-3 * np.eye(nv)
    H[nv, nv] = 1e4
    g = np.zeros(nv + 1)
    g[:nv] = rng.normal(size=nv) * 3.0
    C = np.zeros((m, nv + 1))
    C[:, :nv] = rng.normal(size=(m, nv))
    C[:, nv] = 1.0
    l = rng.normal(size=m)
    l[rng.random(m) < 0.3] = -1e20  # empty rows, as the damper leaves them
    u = np.full(m, 1e20)
    lb, ub = np.zeros(nv + 1), np.full(nv + 1, 1e20)
    lb[:nv], ub[:nv] = -rng.uniform(0.2, 2.0, nv), rng.uniform(0.2, 2.0, nv)
    return H, g, C, l, u, lb, ub


def reference(H, g, C, l, u, lb, ub):
    """The optimum from DAQP, a dual active-set solver (ProxQP's 1e-10 tolerance on the residuals
    still leaves 1e-6 in x on these conditionings)."""
    res = DAQP(iter_limit=1000, time_limit=1.0, primal_tol=1e-12).solve("ref", H, g, C, l, u, lb, ub)
    assert res.x is not None, res.status
    return res.x


@QP
@given(seed=st.integers(0, 2**32 - 1), bulk=st.booleans())
def test_the_right_active_set_gives_the_optimum_at_once(seed, bulk):
    rng = np.random.default_rng(seed)
    prob = random_qp(rng)
    x_ref = reference(*prob)
    n, m = prob[0].shape[0], prob[2].shape[0]
    rows, box = np.zeros(m, dtype=np.int64), np.zeros(n, dtype=np.int64)
    AS.active_of(x_ref, prob[2], prob[3], prob[4], prob[5], prob[6], 1e-7, rows, box)
    x = np.zeros(n)
    steps = AS.refine(*prob, rows, box, 1e-9, x, 4, bulk, AS.workspace(n, m))
    assert steps >= 0, "the optimum's own active set was rejected"
    np.testing.assert_allclose(x, x_ref, rtol=0, atol=1e-6)


@QP
@given(seed=st.integers(0, 2**32 - 1), flips=st.integers(1, 4), bulk=st.booleans())
def test_a_wrong_guess_is_repaired_or_given_up_never_wrong(seed, flips, bulk):
    """Start from the optimum's active set with `flips` entries changed: refine (one constraint
    per repair, or all at once) either finds the optimum (then x is DAQP's) or says it did not."""
    prob, x_ref, rows, box = wrong_guess(np.random.default_rng(seed), flips)
    x = np.zeros(len(x_ref))
    steps = AS.refine(*prob, rows, box, 1e-9, x, 16, bulk, AS.workspace(box.shape[0], rows.shape[0]))
    if steps >= 0:
        np.testing.assert_allclose(x, x_ref, rtol=0, atol=1e-6)


def wrong_guess(rng, flips):
    """A random problem, its optimum (DAQP) and the optimum's active set with `flips` entries
    changed (rows that stand for a constraint, and bounds)."""
    prob = random_qp(rng)
    x_ref = reference(*prob)
    H, _, C, l, u, lb, ub = prob
    n, m = H.shape[0], C.shape[0]
    rows, box = np.zeros(m, dtype=np.int64), np.zeros(n, dtype=np.int64)
    AS.active_of(x_ref, C, l, u, lb, ub, 1e-7, rows, box)
    real = [("row", r) for r in range(m) if l[r] > -1e19] + [("box", i) for i in range(n)]  # not the empty rows
    for k in rng.choice(len(real), size=min(flips, len(real)), replace=False):
        kind, i = real[k]
        target = rows if kind == "row" else box
        target[i] = AS.FREE if target[i] != AS.FREE else AS.LOWER
    return prob, x_ref, rows, box


@pytest.mark.parametrize("bulk", [False, True])
def test_most_wrong_guesses_are_repaired(bulk):
    """The repairs are worth their work: of 100 guesses with 1-3 entries wrong, most are repaired
    to the optimum."""
    rng = np.random.default_rng(11)
    repaired = 0
    for k in range(100):
        prob, x_ref, rows, box = wrong_guess(rng, 1 + k % 3)
        x = np.zeros(len(x_ref))
        if AS.refine(*prob, rows, box, 1e-9, x, 16, bulk, AS.workspace(box.shape[0], rows.shape[0])) >= 0:
            repaired += 1
            np.testing.assert_allclose(x, x_ref, rtol=0, atol=1e-6)
    assert repaired > 50, f"{repaired} of 100 wrong guesses repaired"


def test_guess_from_the_violated_rows_and_carry_over_by_key():
    """ActiveSetGuess: the first answer comes from the rows the start point violates, the next
    from the previous set carried to rows that now stand in other slots (keys permuted)."""
    rng = np.random.default_rng(3)
    for _ in range(50):
        prob = random_qp(rng)
        H, g, C, l, u, lb, ub = prob
        start = np.zeros(H.shape[0])
        start[:-1] = np.linalg.solve(H[:-1, :-1], -g[:-1])
        if np.all(C[:, :-1] @ start[:-1] >= l):
            continue
        x_ref = reference(*prob)
        keys = np.arange(C.shape[0], dtype=np.int64)
        guess = AS.ActiveSetGuess(H.shape[0], C.shape[0], C.shape[0])
        which = guess.solve(*prob, keys, start)
        if which is None:
            continue
        assert which == "violated"
        np.testing.assert_allclose(guess.x, x_ref, atol=1e-6)
        perm = rng.permutation(C.shape[0])
        which = guess.solve(H, g, C[perm], l[perm], u[perm], lb, ub, keys[perm], start)
        assert which == "previous"
        np.testing.assert_allclose(guess.x, x_ref, atol=1e-6)
        return
    pytest.fail("no random problem had a violated start that the guess solved")


def test_controller_answers_agree_with_and_without_guesses():
    """Experiment 1 in qp mode on Justin: at every state of the run made with the guesses, the
    controller without them, solving with DAQP, gives the same velocity (ProxQP's answers, at its
    eps_abs 1e-6, are up to 1e-2 rad/s off both along the weakly damped directions); the guesses
    answer most of the ticks on which a row binds."""
    robot = wbc.robots.load("justin")
    log = ik.experiment1("qp", duration=3.0, robot=robot)
    guessed = sum(s.startswith("active set") for s in log.status)
    bound = sum(s != "unconstrained" for s in log.status)
    assert bound > 300 and guessed > 0.5 * bound, (guessed, bound)
    plain = ik.stack(robot, "qp")
    plain_ctrl = KinematicController(robot, plain.tasks, plain.avoidance, active_set=False, solver="daqp")
    guess_ctrl = ik.stack(robot, "qp")
    worst = 0.0
    for q, tgt_t in zip(log.q[::10], log.t[::10], strict=True):
        for c in (plain_ctrl, guess_ctrl):  # the same targets: experiment 1's at time t
            next(t for t in c.tasks if t.name == "right").set_target(_target_at(robot, tgt_t))
        worst = max(worst, float(np.abs(plain_ctrl.compute(q) - guess_ctrl.compute(q)).max()))
    assert worst < 1e-6, f"the answers differ by {worst:.2e} rad/s"


def _target_at(robot, t):
    """Experiment 1's right target at time t (wbc.kinematic.scenarios.experiment1's path)."""
    import pinocchio as pin

    tcp = ik._tcp_poses(robot)
    a, b = tcp["right"].translation, tcp["left"].translation
    past = b + 0.15 * (b - a) / np.linalg.norm(b - a)
    s = ik._min_jerk((t - 0.5) / 2.0)
    return pin.SE3(tcp["right"].rotation, a + s * (past - a))


def test_an_alternating_active_set_is_found_from_the_tick_before():
    """Problems A, B, A, B with different active sets (a motion alternating tick by tick): without
    repairs (steps=0) the third and fourth are answered by the active set of two ticks before."""
    rng = np.random.default_rng(5)
    found = 0
    for _ in range(200):
        A, B = random_qp(rng), random_qp(rng)
        xa, xb = reference(*A), reference(*B)
        sets = []
        for prob, x_ref in ((A, xa), (B, xb)):
            rows, box = np.zeros(prob[2].shape[0], dtype=np.int64), np.zeros(len(x_ref), dtype=np.int64)
            AS.active_of(x_ref, *prob[2:], 1e-7, rows, box)
            sets.append((rows.copy(), box.copy()))
        if all(np.array_equal(a, b) for a, b in zip(*sets, strict=True)):
            continue  # the same active set: not alternating
        keys = np.arange(A[2].shape[0], dtype=np.int64)
        guess = AS.ActiveSetGuess(len(xa), A[2].shape[0], A[2].shape[0], steps=0)
        if not (guess.polish(xa, *A, keys, 1e-7) and guess.polish(xb, *B, keys, 1e-7)):
            continue
        for prob, x_ref in ((A, xa), (B, xb)):
            assert guess.solve(*prob, keys, np.full(len(x_ref), 1e3)) == "earlier"
            np.testing.assert_allclose(guess.x, x_ref, atol=1e-6)
        found += 1
        if found == 5:
            return
    pytest.fail(f"only {found} alternating pairs of problems")


@QP
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 8))
def test_cholesky_against_numpy_and_a_dependent_row(seed, n):
    """wbc.linalg.cholesky: numpy's factor for a positive definite matrix; for S = A A^T
    with row k of A a combination of the rows before it, the first failing column is k."""
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(n, n + 2))
    S = A @ A.T
    L = np.zeros((n, n))
    assert cholesky(S, L, 1e-12) == -1
    np.testing.assert_allclose(L, np.linalg.cholesky(S), rtol=1e-10, atol=1e-12)
    b, out = rng.normal(size=n), np.zeros(n)
    assert solve_spd(S, b, np.zeros((n, n)), out)
    np.testing.assert_allclose(S @ out, b, rtol=1e-8, atol=1e-10)
    if n >= 2:
        k = int(rng.integers(1, n))
        A[k] = rng.normal(size=k) @ A[:k]
        assert cholesky(A @ A.T, np.zeros((n, n)), 1e-12) == k
