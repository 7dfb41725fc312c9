"""Bad inputs of wbc.qp: QPSettings, the solvers and the constraints.

Every bad input named; the rows' rules and helpers: tests/inputs.py."""

from __future__ import annotations

import numpy as np
import pytest
from inputs import INF, NAN, Table, check_row, controller, in_place

from wbc.collision.config import PairConfig
from wbc.qp import QPSettings
from wbc.qp.constraints import JointLimits, PairBarriers, TorqueBounds
from wbc.qp.solvers import DAQP, ProxQP, QPSolversBackend, make_solver

rows = Table()


# ---------------------------------------------------------------- QPSettings

POSITIVE = ("k1", "k2", "band", "slack_weight", "kq1", "kq2", "T_v", "q_band", "a_relax_q", "budget")
NONNEGATIVE = ("margin", "a_relax", "relaxed_above")
for field in POSITIVE:
    rows("QPSettings", *[(f"{field}={value!r}", (lambda c, f=field, x=value: QPSettings(**{f: x})), ValueError,
                          rf"QPSettings\.{field} must be") for value in (NAN, INF, -1.0, 0, "1", True, None)])
for field in NONNEGATIVE:
    rows("QPSettings", *[(f"{field}={value!r}", (lambda c, f=field, x=value: QPSettings(**{f: x})), ValueError,
                          rf"QPSettings\.{field} must be") for value in (NAN, -INF, -0.5, "0.1", False)])


def _qps_convert(c):
    s = QPSettings(k1=np.float64(3), joint_rows=np.int64(2), margin=0)
    assert type(s.k1) is float and s.k1 == 3.0 and type(s.joint_rows) is int and s.margin == 0.0
    assert QPSettings(joint_rows=0).joint_rows == 0


def _qps_set_later(c):
    s = QPSettings()
    s.slack_weight = -1.0


rows("QPSettings",
     ("joint_rows=-1 (heap corruption)", lambda c: QPSettings(joint_rows=-1), ValueError, r"QPSettings\.joint_rows"),
     ("joint_rows=1.5", lambda c: QPSettings(joint_rows=1.5), ValueError, r"QPSettings\.joint_rows"),
     ("joint_rows=True", lambda c: QPSettings(joint_rows=True), ValueError, r"QPSettings\.joint_rows"),
     ("joint_rows='3'", lambda c: QPSettings(joint_rows="3"), ValueError, r"QPSettings\.joint_rows"),
     ("joint_rows=nan", lambda c: QPSettings(joint_rows=NAN), ValueError, r"QPSettings\.joint_rows"),
     ("slack_weight<0 set after construction", _qps_set_later, ValueError, r"QPSettings\.slack_weight"),
     ("unknown field set", lambda c: setattr(QPSettings(), "k3", 1.0), ValueError, r"QPSettings has no field 'k3'"),
     ("numpy numbers converted", _qps_convert, None, None),
     ("controller qp_settings a dict", lambda c: controller(c, qp_settings={"k1": 1.0}), ValueError,
      r"qp_settings\) must be a wbc\.qp\.QPSettings"))


# ---------------------------------------------------------------- solvers and constraints

rows("solvers",
     ("ProxQP eps_abs 0", lambda c: ProxQP(eps_abs=0.0), ValueError, r"eps_abs must be finite and > 0"),
     ("ProxQP eps_abs NaN", lambda c: ProxQP(eps_abs=NAN), ValueError, r"eps_abs must be finite and > 0"),
     ("ProxQP eps_abs a string", lambda c: ProxQP(eps_abs="1e-7"), ValueError, r"eps_abs must be a number > 0"),
     ("ProxQP max_iter 0", lambda c: ProxQP(max_iter=0), ValueError, r"max_iter must be an integer >= 1"),
     ("ProxQP max_iter 1.5", lambda c: ProxQP(max_iter=1.5), ValueError, r"max_iter must be an integer >= 1"),
     ("ProxQP max_iter True", lambda c: ProxQP(max_iter=True), ValueError, r"max_iter must be an integer >= 1"),
     ("ProxQP max_iter_in -1", lambda c: ProxQP(max_iter_in=-1), ValueError, r"max_iter_in must be an integer >= 1"),
     ("DAQP iter_limit 0", lambda c: DAQP(iter_limit=0), ValueError, r"iter_limit must be an integer >= 1"),
     ("DAQP time_limit 0", lambda c: DAQP(time_limit=0.0), ValueError, r"time_limit must be finite and > 0"),
     ("DAQP time_limit a string", lambda c: DAQP(time_limit="1ms"), ValueError, r"time_limit must be a number > 0"),
     ("DAQP primal_tol -1", lambda c: DAQP(primal_tol=-1.0), ValueError, r"primal_tol must be finite and > 0"),
     ("DAQP primal_tol NaN", lambda c: DAQP(primal_tol=NAN), ValueError, r"primal_tol must be finite and > 0"),
     ("make_solver bogus", lambda c: make_solver("cplex"), ValueError, r"solver must be one of"),
     ("make_solver None", lambda c: make_solver(None), ValueError, r"solver must be one of"),
     ("make_solver a list", lambda c: make_solver(["proxqp"]), ValueError, r"solver must be one of"),
     ("make_solver qpsolvers bogus", lambda c: make_solver("qpsolvers:cplex"), ValueError, r"solver must be one of"),
     ("QPSolversBackend bogus", lambda c: QPSolversBackend("cplex"), ValueError, r"solver must be one of"),
     ("QPSolversBackend 5", lambda c: QPSolversBackend(5), ValueError, r"solver must be one of"),
     )


def _pairs(c, d_start=0.3):
    return PairConfig.from_distances(len(c.two.skeleton.pairs), [d_start])


def _torque_bounds_view(c):
    tb = TorqueBounds(c.two)
    tb.limit = [1, 2, 3, 4]
    assert tb.limit.dtype == float and not tb.limit.flags.writeable
    assert np.array_equal(TorqueBounds(c.two, limit=np.full(4, INF)).limit, np.full(4, INF))


rows("constraints",
     ("TorqueBounds limit wrong length", lambda c: TorqueBounds(c.two, limit=np.ones(3)), ValueError,
      r"limit must be \(4,\) torques > 0 N m"),
     ("TorqueBounds limit 0", lambda c: TorqueBounds(c.two, limit=np.zeros(4)), ValueError, r"limit must be \(4,\)"),
     ("TorqueBounds limit negative", lambda c: TorqueBounds(c.two, limit=-np.ones(4)), ValueError, r"limit must be"),
     ("TorqueBounds limit NaN", lambda c: TorqueBounds(c.two, limit=np.full(4, NAN)), ValueError, r"limit must be"),
     ("TorqueBounds limit strings", lambda c: TorqueBounds(c.two, limit=["a"] * 4), ValueError, r"limit must be"),
     ("TorqueBounds limit a number", lambda c: TorqueBounds(c.two, limit=5.0), ValueError, r"limit must be \(4,\)"),
     ("TorqueBounds set limit wrong length", lambda c: setattr(TorqueBounds(c.two), "limit", np.ones(2)), ValueError,
      r"limit must be \(4,\)"),
     ("TorqueBounds limit[0] = NaN in place", lambda c: in_place(TorqueBounds(c.two), "limit"), ValueError,
      r"read-only"),
     ("TorqueBounds limits converted", _torque_bounds_view, None, None),
     ("JointLimits K -1", lambda c: JointLimits(c.two, K=-1), ValueError, r"K \(QPSettings\.joint_rows\) must be"),
     ("JointLimits K 2.0", lambda c: JointLimits(c.two, K=2.0), ValueError, r"K \(QPSettings\.joint_rows\) must be"),
     ("JointLimits T_v 0", lambda c: JointLimits(c.two, T_v=0.0), ValueError, r"T_v must be finite and > 0"),
     ("JointLimits kq1 NaN", lambda c: JointLimits(c.two, kq1=NAN), ValueError, r"kq1 must be finite and > 0"),
     ("PairBarriers d_start NaN", lambda c: PairBarriers(c.two, _pairs(c, NAN)), ValueError,
      r"pairs must be a wbc\.collision\.config\.PairConfig .* d_start finite and >= 0"),
     ("PairBarriers d_start a number", lambda c: PairBarriers(c.two, 0.3), ValueError, r"pairs must be a wbc"),
     ("PairBarriers margin -1", lambda c: PairBarriers(c.two, _pairs(c), margin=-1.0), ValueError,
      r"margin must be finite"),
     ("PairBarriers a_relax NaN", lambda c: PairBarriers(c.two, _pairs(c), a_relax=NAN), ValueError,
      r"a_relax must be"),
     ("PairBarriers band 0", lambda c: PairBarriers(c.two, _pairs(c), band=0.0), ValueError,
      r"band must be finite and > 0"),
     )


@pytest.mark.parametrize("call, error, match", rows.params)
def test_bad_input(request, row_objects, call, error, match):
    check_row(request, row_objects, call, error, match)
