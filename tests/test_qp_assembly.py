"""The torque QP's assembly in one compiled call (wbc.qp.assembly): the same rows as each
constraint's own fill, and no allocation per tick after warm-up (tracemalloc, which also sees
numba's own arrays: numba allocates them through Python's raw allocator)."""

import gc
import tracemalloc

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from test_qp import closing_state

import wbc
from wbc.qp.assembly import predict
from wbc.qp.constraints import PairBarriers
from wbc.qp.constraints.pairs import choose_pairs
from wbc.qp.feasibility import feasible
from wbc.sim.scenarios import arm_stack, justin_stack


def converging_state(robot, pairs=3, speed=1.5):
    """Neutral, with the `pairs` closest robot pairs closing at `speed` rad/s at most (their
    clearance gradients, negated)."""
    s = wbc.State(robot)
    s.update(robot.neutral(), np.zeros(robot.nv))
    near = np.argsort(s.pairs.clearance)[:pairs]
    v = -s.pairs.grad[near].sum(axis=0)
    return robot.neutral(), v * speed / np.abs(v).max()


@pytest.fixture(scope="module")
def g1():
    return wbc.robots.load("g1")


def reference_rows(qp, state, tau0, tau_ext):
    """G, lq, uq, lb, ub and whether tau0 meets them, from each constraint's own fill and bounds
    into fresh arrays (the path before the fused assembly)."""
    G, lq, uq = np.full_like(qp.G, np.nan), np.full_like(qp.lq, np.nan), np.full_like(qp.uq, np.nan)
    lb, ub = np.zeros_like(qp.lb), np.zeros_like(qp.ub)
    nv = qp.nv
    h_eff, qdd0 = np.zeros(nv), np.zeros(nv)
    predict(state.L, tau0, state.nle, tau_ext, h_eff, np.zeros(nv), qdd0, lb, ub, qp._lb0, qp._ub0)
    for c, ctx in zip(qp.constraints, qp._layout.contexts, strict=True):
        sl = qp.row_slices[c.name]
        if isinstance(c, PairBarriers):  # a fresh copy, so that its written flag starts from scratch
            c = PairBarriers(qp.robot, qp.pair_config, c.k1, c.k2, qp.settings.margin, qp.settings.band, c.a_relax,
                             qp.settings.pair_rows)
            G[sl], lq[sl], uq[sl] = 0.0, -np.inf, np.inf
        if c.rows:
            c.fill(state, ctx, G[sl], lq[sl], uq[sl])
        c.bounds(state, lb, ub)
    return G, lq, uq, lb, ub, feasible(tau0, qdd0, G, lq, uq, lb, ub)


@pytest.mark.parametrize("case", ["justin", "justin_tau_ext", "g1_selected", "g1"])
def test_the_fused_assembly_writes_each_constraints_rows_bit_for_bit(justin, g1, case):
    """At a state where rows bind (and, for G1, with QPSettings(pair_rows=12): the 12 closest pairs
    chosen each tick), TorqueQP.assemble's one compiled call writes exactly the rows, bounds and
    verdict that the constraints' own fill and bounds write."""
    robot = justin if case.startswith("justin") else g1
    settings = wbc.qp.QPSettings(pair_rows=12) if case == "g1_selected" else None
    ctrl = (justin_stack(robot, "qp") if robot is justin else arm_stack(robot, "qp"))
    if settings is not None:
        ctrl = wbc.Controller(robot, ctrl.tasks, mode="qp", qp_settings=settings)
    q, v = closing_state(robot) if robot is justin else converging_state(robot)
    tau_ext = np.random.default_rng(3).normal(size=robot.nv) if case == "justin_tau_ext" else None
    ctrl.compute(q, v, 0.0, tau_ext)
    qp, state = ctrl.qp, ctrl.state
    tau0 = ctrl.diagnostics.torques.sum(axis=0)
    ok = qp.assemble(state, tau0, tau_ext)
    G, lq, uq, lb, ub, ok_ref = reference_rows(qp, state, tau0, np.zeros(robot.nv) if tau_ext is None else tau_ext)
    assert ok == ok_ref is False  # rows bind here
    assert qp.pairs.active.sum() >= 2
    for ours, ref in ((qp.G, G), (qp.lq, lq), (qp.uq, uq), (qp.lb, lb), (qp.ub, ub)):
        np.testing.assert_array_equal(ours, ref)


def test_torque_limits_set_after_the_first_tick_reach_the_assembly(justin):
    """TorqueBounds.limit set later is written in place: the compiled assembly's box bounds follow."""
    ctrl = justin_stack(justin, "qp")
    q, v = closing_state(justin)
    ctrl.compute(q, v)
    bounds = ctrl.qp.torque
    bounds.limit = np.full(justin.nv, 3.0)
    ctrl.qp.assemble(ctrl.state, np.zeros(justin.nv))
    np.testing.assert_array_equal(ctrl.qp.ub[:justin.nv], 3.0)
    np.testing.assert_array_equal(ctrl.qp.lb[:justin.nv], -3.0)


@settings(max_examples=200, deadline=None)
@given(clear=st.lists(st.sampled_from([0.0, 0.01, 0.02, 0.05, 0.2, np.nan]), min_size=1, max_size=30),
       K=st.integers(0, 12))
def test_choose_pairs_is_a_stable_selection(clear, K):
    """choose_pairs against a stable sort: the pairs within d_start (0.1 m) in index order when at
    most K of them, else the K of smallest clearance in order of clearance, ties by index; -1 pads."""
    c = np.array(clear)
    d_start = np.full(c.size, 0.1)
    inside = np.flatnonzero(c < d_start)
    want = inside if inside.size <= K else inside[np.argsort(c[inside], kind="mergesort")[:K]]
    chosen, active = np.full(K, 99, dtype=np.int64), np.ones(c.size, dtype=np.bool_)
    choose_pairs(c, d_start, chosen, active)
    np.testing.assert_array_equal(chosen[:want.size], want)
    assert np.all(chosen[want.size:] == -1) and not active.any()


def peak(fn) -> int:
    """The traced memory (bytes) that one call of fn allocates at its peak beyond what it keeps."""
    tracemalloc.reset_peak()
    before = tracemalloc.get_traced_memory()[0]
    fn()
    return tracemalloc.get_traced_memory()[1] - before


#: a call's own transients: numba's dispatcher takes 48 bytes per argument, the measurement 64
CALL = 400


@pytest.mark.parametrize("name", ["justin", "g1"])
def test_no_allocation_per_tick_after_warm_up(justin, g1, name):
    """On ticks where rows bind, after a warm-up: the fused assembly and the torque form allocate
    no array (their peak stays below CALL bytes, less than the QP's row bounds l), on G1 as on
    Justin; a whole solve by the active-set guesses allocates only its result records (far less
    than its problem's C, which it does not copy); and over a thousand ticks the live traced
    memory grows by less than 32 bytes a tick, less than any array would (numba keeps some of the
    56-byte blocks it takes per call for a while: up to 23 kB a thousand ticks measured, falling to
    nothing once its pool is full, about 3,000 ticks in)."""
    robot = justin if name == "justin" else g1
    ctrl = justin_stack(robot, "qp") if robot is justin else arm_stack(robot, "qp")
    q, v = closing_state(robot) if robot is justin else converging_state(robot)
    ticks = iter(range(10**6))

    def tick():
        k = next(ticks)
        ctrl.compute(q + 0.001 * (k % 40) * v, v, 0.001 * k)

    for _ in range(40):
        tick()
    qp, state = ctrl.qp, ctrl.state
    assert ctrl.diagnostics.qp.status.startswith("active set")
    tau0 = ctrl.diagnostics.torques.sum(axis=0)
    assert qp.l.nbytes > CALL  # the rows' bounds alone are more than a call's allowance
    tracemalloc.start()
    try:
        assemble = max(peak(lambda: qp.assemble(state, tau0)) for _ in range(5))
        form = max(peak(lambda: qp.to_torque(state, tau0)) for _ in range(5))
        solve = max(peak(lambda: qp.solve(state, tau0)) for _ in range(5))
        for _ in range(2000):
            tick()
        gc.collect()
        live = tracemalloc.get_traced_memory()[0]
        for _ in range(1000):
            tick()
        gc.collect()
        grown = tracemalloc.get_traced_memory()[0] - live
    finally:
        tracemalloc.stop()
    assert ctrl.diagnostics.qp.status != "unconstrained"
    assert assemble < CALL and form < CALL, (assemble, form)
    assert solve < 4096 < qp.C.nbytes, solve
    assert grown < 32 * 1024, grown  # less than 32 bytes a tick: not an array a tick (an nv vector is 250)


def test_the_tick_kernels_and_tasks_allocate_nothing(justin):
    """After a warm-up at a state where pairs are active: the State's compiled tick (every pair, the
    frames, M's factor) and its input check, and the gravity, posture, joint-limit and skeleton
    tasks, each peak below CALL bytes per call (no array). Left out: pinocchio's bindings, which
    return copies (crba's M, 2.4 kB a tick on Justin; log3 and Jlog3 in the impedance)."""
    from wbc.state import kernels

    ctrl = justin_stack(justin, "sum")
    q, v = closing_state(justin)
    for k in range(50):
        ctrl.compute(q + 0.001 * k * v, v, 0.001 * k)
    state = ctrl.state
    assert state.pairs.clearance.min() < 0.3
    out = np.zeros(justin.nv)
    tracemalloc.start()
    try:
        peaks = {"tick": max(peak(lambda: kernels.tick_bound(state._tick_args)) for _ in range(5)),
                 "prepare": max(peak(lambda: kernels.prepare_bound(q, v, state._prepare_args)) for _ in range(5))}
        for task in ctrl.tasks:
            if not isinstance(task, wbc.tasks.CartesianImpedance):
                peaks[task.name] = max(peak(lambda t=task: t.compute(state, out)) for _ in range(5))
    finally:
        tracemalloc.stop()
    assert set(peaks) == {"tick", "prepare", "gravity", "posture", "joint_limits", "skeleton"}
    assert max(peaks.values()) < CALL, peaks


@settings(max_examples=300, deadline=None)
@given(st.integers(1, 5).flatmap(lambda n: st.tuples(
    st.lists(st.sampled_from([0.0, -2.0, -0.5, 0.5, 1.0, 3.0]), min_size=n, max_size=n),
    st.lists(st.floats(-3.0, 3.0), min_size=n, max_size=n),
    st.lists(st.floats(0.0, 4.0), min_size=n, max_size=n))),
    st.floats(-20.0, 20.0), st.floats(0.0, 20.0))
def test_a_row_is_redundant_exactly_when_every_vertex_of_the_box_meets_it(case, lo, width):
    """redundant(c, lo, hi, lb, ub) against the brute force: c x over every vertex of the box
    (a linear function's extremes over a box are at its vertices)."""
    import itertools

    from wbc.qp.assembly import redundant
    c, lb, w = (np.array(x) for x in case)
    ub, hi = lb + w, lo + width
    values = [c @ np.where(np.array(corner), ub, lb) for corner in itertools.product([False, True], repeat=c.size)]
    assert redundant(c, lo, hi, lb, ub) == (min(values) >= lo and max(values) <= hi)


def test_redundant_reads_an_unbounded_slack_column():
    """A slack column (0 <= s < inf) lifts a lower bound without limit but never lowers it; a zero
    coefficient adds nothing however wide its column's box (no 0 * inf)."""
    from wbc.qp.assembly import redundant
    lb, ub = np.array([-1.0, 0.0, -np.inf]), np.array([1.0, np.inf, np.inf])
    assert redundant(np.array([2.0, 1.0, 0.0]), -2.0, np.inf, lb, ub)  # least 2 * -1 + 0
    assert not redundant(np.array([2.0, 1.0, 0.0]), -1.9, np.inf, lb, ub)
    assert not redundant(np.array([2.0, -1.0, 0.0]), -2.0, np.inf, lb, ub)  # a negative slack term has no floor
    assert not redundant(np.array([2.0, 1.0, 0.0]), -2.0, 5.0, lb, ub)  # nor a positive one a ceiling


@pytest.mark.parametrize("name", ["talos", "g1"])
def test_rows_no_torque_can_violate_are_left_out_and_the_optimum_is_the_same(name):
    """At every 20th state of the robot.s arm_push (sum mode), every solved tick's QP (rows the
    torque box makes redundant left empty, wbc.qp.assembly.to_torque) has DAQP's optimum of the
    same QP formed without leaving any out (C = G_q M^-1 in numpy, from the rows over qdd), and
    some ticks leave rows out (TALOS: most of its nonempty pair rows)."""
    import qpsolvers

    robot = wbc.robots.load(name)
    log = wbc.scenarios.arm_push(robot, "sum", progress=False)
    ctrl = arm_stack(robot, "qp")
    qp, nv = ctrl.qp, robot.nv
    left_out = solved = 0
    for q, v, t in zip(log.q[::20], log.v[::20], log.t[::20], strict=True):
        ctrl.compute(q, v, float(t))
        if ctrl.diagnostics.qp.status == "unconstrained":
            continue
        solved += 1
        Minv, h_eff = ctrl.state.Minv, qp._h_eff
        full = ~((qp.lq == -np.inf) & (qp.uq == np.inf))
        C = np.hstack([qp.G[full, :nv] @ Minv, qp.G[full, nv:]])
        shift = qp.G[full, :nv] @ Minv @ h_eff
        ours = ~((qp.l == -np.inf) & (qp.u == np.inf))
        left_out += full.sum() - ours.sum()
        assert not np.any(ours & ~full)
        np.testing.assert_allclose(qp.C[ours], C[ours[full]], rtol=1e-12, atol=1e-12)
        kept = ours[full]
        out = C[~kept, :nv]  # each left-out row holds at its worst torque in the box
        assert np.all((out * np.where(out > 0, qp.lb[:nv], qp.ub[:nv])).sum(axis=1)
                      >= (qp.lq[full] + shift)[~kept] - 1e-9)
        args = dict(P=qp.H, q=qp.g, lb=qp.lb, ub=qp.ub, solver="daqp")
        lo_hi = (qp.lq[full] + shift, qp.uq[full] + shift)
        pick = [np.isfinite(lo_hi[0]), np.isfinite(lo_hi[1])]
        x_full = qpsolvers.solve_qp(G=np.vstack([-C[pick[0]], C[pick[1]]]),
                                    h=np.concatenate([-lo_hi[0][pick[0]], lo_hi[1][pick[1]]]), **args)
        ours_rows = qp.C[ours]
        lo, hi = qp.l[ours], qp.u[ours]
        x_ours = qpsolvers.solve_qp(G=np.vstack([-ours_rows[np.isfinite(lo)], ours_rows[np.isfinite(hi)]]),
                                    h=np.concatenate([-lo[np.isfinite(lo)], hi[np.isfinite(hi)]]), **args)
        np.testing.assert_allclose(x_ours[:nv], x_full[:nv], rtol=1e-9, atol=1e-9 * np.abs(x_full[:nv]).max())
        np.testing.assert_allclose(ctrl.qp.x[:nv], x_full[:nv], rtol=1e-6, atol=1e-6 * np.abs(x_full[:nv]).max())
    assert solved >= 5
    assert left_out > (solved if name == "talos" else 0)
