"""Bad inputs of wbc.Controller: construction, compute and mode.

Every bad input named; the rows' rules and helpers: tests/inputs.py."""

from __future__ import annotations

import numpy as np
import pytest
from inputs import INF, NAN, Rows, Table, check_row, compute, controller, in_place, q_with
from wbc.tasks import GravityCompensation, JointPosture, SkeletonAvoidance

import wbc
from wbc.qp.solvers import ProxQP

rows = Table()


# ---------------------------------------------------------------- Controller(...), compute, mode

def _tau_ext_nan_fallback(c):
    """tau_ext NaN in QP mode: documented fallback, ignored for the tick and reported."""
    tau = compute(c.qp, c, tau_ext=np.full(17, NAN))
    assert np.all(np.isfinite(tau)) and "tau_ext not finite" in c.qp.diagnostics.fallback


def _converted_inputs(c):
    """Lists, ints, float32 and read-only arrays are converted; the torque is the float input's."""
    ref = compute(c.sum, c)
    q = c.q.copy()
    q.flags.writeable = False
    for qq, vv in ((list(c.q), [0] * 17), (q, np.zeros(17, dtype=int)), (c.q.astype(np.float32), c.v)):
        np.testing.assert_allclose(compute(c.sum, c, qq, vv), ref, rtol=1e-5, atol=1e-4)
    assert compute(c.sum, c, t=np.float32(1.0)).shape == (17,)


def _t_backwards(c):
    compute(c.sum, c, t=1.0)
    compute(c.sum, c, t=0.5, reset=False)


rows("Controller",
     ("robot None", lambda c: wbc.Controller(None, []), ValueError, r"robot must be a wbc\.Robot"),
     ("tasks one task, not a list", lambda c: wbc.Controller(c.two, GravityCompensation(c.two)), ValueError, r"tasks"),
     ("tasks an object", lambda c: controller(c, [object()]), ValueError, r"tasks\[0\] must be a wbc\.tasks\.Task"),
     ("tasks duplicate names", lambda c: controller(c, [GravityCompensation(c.two), GravityCompensation(c.two)]),
      ValueError, r"tasks must have distinct names"),
     ("task of another robot", lambda c: controller(c, [JointPosture(c.justin)]), ValueError,
      r"task 'posture' .*robot"),
     ("mode bogus", lambda c: controller(c, mode="lqr"), ValueError, r"mode must be one of \('sum', 'qp'\)"),
     ("mode None", lambda c: controller(c, mode=None), ValueError, r"mode must be one of"),
     ("mode a list", lambda c: controller(c, mode=["sum"]), ValueError, r"mode must be one of"),
     ("levels 5", lambda c: controller(c, levels=5), ValueError, r"levels"),
     ("levels a string", lambda c: controller(c, levels="gravity"),
      ValueError, r"levels\[0\] must be a non-empty list"),
     ("levels with an empty level", lambda c: controller(c, levels=[["gravity"], []]), ValueError,
      r"levels\[1\] must be a non-empty list"),
     ("levels unknown task", lambda c: controller(c, levels=[["gravity", "posture"]]), ValueError,
      r"levels\[0\]: 'posture' is not one of the controller's tasks"),
     ("levels missing task", lambda c: controller(c, [GravityCompensation(c.two), JointPosture(c.two)],
                                                  levels=[["gravity"]]), ValueError,
      r"levels: .*missing \['posture'\]"),
     ("levels task twice", lambda c: controller(c, levels=[["gravity"], ["gravity"]]), ValueError,
      r"levels: task 'gravity' is in more than one level"),
     ("master without levels", lambda c: controller(c, [SkeletonAvoidance(c.two, master="left")]), ValueError,
      r"task 'skeleton' names a master or slaves: give the controller its priority levels"),
     ("backend bogus", lambda c: controller(c, backend="fcl"),
      ValueError, r"backend must be one of \('analytic', 'coal'\)"),
     ("backend 5", lambda c: controller(c, backend=5), ValueError, r"backend must be one of"),
     ("qp_solver bogus", lambda c: controller(c, qp_solver="gurobi"), ValueError, r"solver must be one of"),
     ("qp_solver 5", lambda c: controller(c, qp_solver=5), ValueError, r"solver must be one of"),
     ("qp_solver a class", lambda c: controller(c, qp_solver=ProxQP), ValueError, r"solver must be one of"),
     ("blend_time -1", lambda c: controller(c, blend_time=-1.0), ValueError, r"blend_time must be finite and >= 0"),
     ("blend_time NaN", lambda c: controller(c, blend_time=NAN), ValueError, r"blend_time must be finite"),
     ("blend_time a string", lambda c: controller(c, blend_time="0.2"), ValueError, r"blend_time must be a number"),
     ("blend_time True", lambda c: controller(c, blend_time=True), ValueError, r"blend_time must be a number"),
     ("blend_time of two", lambda c: controller(c, blend_time=[0.1, 0.2]), ValueError, r"blend_time"),
     ("period 0", lambda c: controller(c, period=0.0), ValueError, r"period must be finite and > 0"),
     ("period -1e-3", lambda c: controller(c, period=-1e-3), ValueError, r"period must be finite and > 0"),
     ("period NaN", lambda c: controller(c, period=NAN), ValueError, r"period must be finite and > 0"),
     ("period True", lambda c: controller(c, period=True), ValueError, r"period must be a number > 0"),
     ("period a string", lambda c: controller(c, period="1e-3"), ValueError, r"period must be a number > 0"),
     ("delay -1", lambda c: controller(c, delay=-1.0), ValueError, r"delay must be finite and >= 0"),
     ("delay inf", lambda c: controller(c, delay=INF), ValueError, r"delay must be finite and >= 0"),
     ("delay of two", lambda c: controller(c, delay=[0.0, 0.1]), ValueError, r"delay"),
     ("velocity_cutoff 0", lambda c: controller(c, velocity_cutoff=0.0), ValueError, r"velocity_cutoff must be finite"),
     ("velocity_cutoff -5", lambda c: controller(c, velocity_cutoff=-5.0), ValueError, r"velocity_cutoff must be"),
     ("velocity_cutoff a string", lambda c: controller(c, velocity_cutoff="50"),
      ValueError, r"velocity_cutoff must be"),
     ("torque_limit wrong length", lambda c: controller(c, torque_limit=np.ones(3)), ValueError,
      r"torque_limit must be None, False or \(4,\) limits > 0"),
     ("torque_limit 0", lambda c: controller(c, torque_limit=np.zeros(4)), ValueError, r"torque_limit must be"),
     ("torque_limit negative", lambda c: controller(c, torque_limit=-np.ones(4)), ValueError, r"torque_limit must be"),
     ("torque_limit NaN", lambda c: controller(c, torque_limit=np.full(4, NAN)), ValueError, r"torque_limit must be"),
     ("torque_limit strings", lambda c: controller(c, torque_limit=["a"] * 4), ValueError, r"torque_limit must be"),
     ("torque_limit True", lambda c: controller(c, torque_limit=True), ValueError, r"torque_limit must be"),
     ("constraints an object", lambda c: controller(c, constraints=[object()]), ValueError,
      r"constraints\[0\] must be a wbc\.qp\.constraints\.Constraint"),
     ("constraints with a duplicate name", lambda c: controller(c, constraints=[Rows()]), ValueError,
      r"constraints must have distinct names"),
     ("constraints 5", lambda c: controller(c, constraints=5), ValueError, r"constraints"),
     ("set mode bogus", lambda c: setattr(c.sum, "mode", "bogus"), ValueError, r"mode must be one of \('sum', 'qp'\)"),
     ("set mode None", lambda c: setattr(c.sum, "mode", None), ValueError, r"mode must be one of"),
     ("set torque_limit -1", lambda c: setattr(controller(c), "torque_limit", -1.0),
      ValueError, r"torque_limit must be"),
     ("torque_limit[0] = NaN in place", lambda c: in_place(controller(c), "torque_limit"), ValueError,
      r"read-only"),
     )

rows("Controller.compute",
     ("q short", lambda c: compute(c.sum, c, q=np.zeros(16)), ValueError, r"q must have shape \(17,\)"),
     ("q long", lambda c: compute(c.sum, c, q=np.zeros(18)), ValueError, r"q must have shape \(17,\)"),
     ("q NaN", lambda c: compute(c.sum, c, q=q_with(c, 3, NAN)), ValueError, r"q must be finite"),
     ("q inf", lambda c: compute(c.sum, c, q=q_with(c, 3, -INF)), ValueError, r"q must be finite"),
     ("q strings", lambda c: compute(c.sum, c, q=["0.1"] * 17), ValueError, r"q must be an array of 17 numbers"),
     ("q 2-D", lambda c: compute(c.sum, c, q=np.zeros((1, 17))), ValueError, r"q must have shape \(17,\)"),
     ("q None", lambda c: c.sum.compute(None, c.v), ValueError, r"q must have shape \(17,\)"),
     ("q of Nones", lambda c: compute(c.sum, c, q=[None] * 17), ValueError, r"q must be finite"),
     ("q a number", lambda c: compute(c.sum, c, q=0.0), ValueError, r"q must have shape \(17,\)"),
     ("q bools", lambda c: compute(c.sum, c, q=np.zeros(17, dtype=bool)), ValueError, r"q must be an array of 17"),
     ("v short", lambda c: compute(c.sum, c, v=np.zeros(3)), ValueError, r"v must have shape \(17,\)"),
     ("v NaN", lambda c: compute(c.sum, c, v=np.full(17, NAN)), ValueError, r"v must be finite"),
     ("v inf", lambda c: compute(c.sum, c, v=np.full(17, INF)), ValueError, r"v must be finite"),
     ("v strings", lambda c: compute(c.sum, c, v="0" * 17), ValueError, r"v must be an array of 17 numbers"),
     ("v dict", lambda c: compute(c.sum, c, v={"a": 1}), ValueError, r"v must (be an array|have shape)"),
     ("t NaN", lambda c: compute(c.sum, c, t=NAN), ValueError, r"t must be a finite number"),
     ("t inf", lambda c: compute(c.sum, c, t=INF), ValueError, r"t must be a finite number"),
     ("t a string", lambda c: compute(c.sum, c, t="0"), ValueError, r"t must be a finite number"),
     ("t None", lambda c: compute(c.sum, c, t=None), ValueError, r"t must be a finite number"),
     ("t True", lambda c: compute(c.sum, c, t=True), ValueError, r"t must be a finite number"),
     ("t a list", lambda c: compute(c.sum, c, t=[0.0]), ValueError, r"t must be a finite number"),
     ("t going backwards", _t_backwards, ValueError, r"t must not go backwards.*ctrl\.reset\(\)"),
     ("tau_ext short (qp)", lambda c: compute(c.qp, c, tau_ext=np.zeros(16)),
      ValueError, r"tau_ext must be 17 numbers"),
     ("tau_ext strings (qp)", lambda c: compute(c.qp, c, tau_ext=["a"] * 17),
      ValueError, r"tau_ext must be 17 numbers"),
     ("tau_ext 2-D (qp)", lambda c: compute(c.qp, c, tau_ext=np.zeros((17, 2))), ValueError, r"tau_ext must be 17"),
     ("tau_ext NaN (qp): documented fallback", _tau_ext_nan_fallback, None, None),
     ("tau_ext a number (qp)", lambda c: compute(c.qp, c, tau_ext=5.0), ValueError, r"tau_ext must be 17 numbers"),
     ("tau_ext short (sum)", lambda c: compute(c.sum, c, tau_ext=np.zeros(3)), ValueError, r"tau_ext must be 17"),
     ("lists, ints, float32, read-only converted", _converted_inputs, None, None),
     )


@pytest.mark.parametrize("call, error, match", rows.params)
def test_bad_input(request, row_objects, call, error, match):
    check_row(request, row_objects, call, error, match)
