"""The library's tasks computed inside the State's compiled tick.

A controller on the analytic backend hands its :class:`GravityCompensation`,
:class:`CartesianImpedance`, :class:`JointPosture` and (one, built-in shape)
:class:`SkeletonAvoidance` tasks to :class:`FusedTasks`. Their parameters are stacked into one
record, and :func:`fused_tick` runs the State's tick (:func:`wbc.tick.tick`) and then each task's
own compiled function (``impedance_torque``, ``posture_torque``, ``avoidance``) in the same call,
writing the same rows and potentials as the tasks' ``compute`` would. This saves the calls, not
arithmetic: on these machines each call from Python into compiled code costs about 0.1 us per
array argument plus the cache misses of switching between calls, which was half the tick.

The tasks keep views into the stacks (their gain, damping and target arrays), so what a user
changes on a task (targets, gains changed in place, ``damping_ratio``, ``q_ref``) is what the next
tick uses. Any other task, or a task already fused by another controller, is computed by its
``compute``.
"""

from __future__ import annotations

from collections.abc import Sequence

import numba
import numpy as np
from numba import types
from numba.experimental import structref

from wbc.repulsion import avoidance
from wbc.state import State
from wbc.tick import tick

from .cartesian_impedance import CartesianImpedance, impedance_torque
from .gravity import GravityCompensation
from .joint_posture import JointPosture, posture_torque
from .skeleton_avoidance import SkeletonAvoidance

#: the fields of :class:`FusedData`, in order
FIELDS = (
    "grav_rows",
    "imp_rows", "imp_frames", "imp_Kp", "imp_Kr", "imp_zeta", "imp_Rd", "imp_pd",
    "post_rows", "post_count", "post_joints", "post_qref", "post_K", "post_D", "post_critical",
    "sk_row", "sk_code", "sk_params", "sk_given", "sk_seg_min", "sk_h", "sk_fa", "sk_fb", "sk_active",
)


@structref.register
class FusedDataType(types.StructRef):
    """numba type of :class:`FusedData`."""

    def preprocess_fields(self, fields):
        return tuple((name, types.unliteral(t)) for name, t in fields)


class FusedData(structref.StructRefProxy):
    """The stacked parameters and outputs of the fused tasks (see :data:`FIELDS`)."""


structref.define_proxy(FusedData, FusedDataType, list(FIELDS))


@numba.njit(cache=True)
def fused_tick(q, v, td, fd, rows, U):  # pragma: no cover - compiled
    """:func:`wbc.tick.tick` on td, then every fused task's row of rows (tasks, nv) and its
    potential U[row]. Returns tick's result; nothing else is computed if tick refused the input."""
    k, T = tick(q, v, td)
    if k < 0:
        return k, T
    tq, tv, L, M, g = td.q, td.v, td.L, td.M, td.g
    grav_rows = fd.grav_rows
    for n in range(grav_rows.shape[0]):
        r = grav_rows[n]
        for j in range(g.shape[0]):
            rows[r, j] = g[j]
        U[r] = 0.0
    imp_rows, imp_frames, Kp, Kr, zeta, Rd, pd = fd.imp_rows, fd.imp_frames, fd.imp_Kp, fd.imp_Kr, fd.imp_zeta, \
        fd.imp_Rd, fd.imp_pd
    fR, fp, fJ = td.fR, td.fp, td.fJ
    for n in range(imp_rows.shape[0]):
        r, f = imp_rows[n], imp_frames[n]
        U[r] = impedance_torque(fR[f], fp[f], fJ[f], Rd[n], pd[n], Kp[n], Kr[n], zeta[n, 0], L, tv, rows[r])
    post_rows, count, joints, qref, K, D, critical = fd.post_rows, fd.post_count, fd.post_joints, fd.post_qref, \
        fd.post_K, fd.post_D, fd.post_critical
    for n in range(post_rows.shape[0]):
        r, c = post_rows[n], count[n]
        U[r] = posture_torque(tq, tv, qref[n], joints[n, :c], K[n, :c], D[n, :c], critical[n, 0], M, rows[r])
    sk_row = fd.sk_row
    if sk_row.shape[0] > 0:
        r = sk_row[0]
        U[r] = avoidance(td.clearance, td.normal, td.Ja, td.Jb, td.pair_a, td.pair_b, tv, L, fd.sk_code,
                         fd.sk_params, fd.sk_given, fd.sk_seg_min, rows[r], fd.sk_h, fd.sk_fa, fd.sk_fb,
                         fd.sk_active)
    return k, T


def _stack(tasks: list, name: str, shape: tuple, dtype=float) -> np.ndarray:
    """The tasks' arrays `name` stacked into (tasks, *shape), each zero-padded to shape; each task's
    attribute becomes a view into its row, so task and stack share their values."""
    out = np.zeros((len(tasks), *shape), dtype=dtype)
    for k, task in enumerate(tasks):
        a = getattr(task, name)
        view = out[k][tuple(slice(0, n) for n in a.shape)]
        view[...] = a
        setattr(task, name, view)
    return out


class FusedTasks:
    """The fused part of a controller's tasks (see the module docstring).

    Args:
        state: the controller's State (analytic backend); the impedances' frames get tracked.
        tasks: the controller's tasks, in row order.

    Attributes: rows, the row indices of the fused tasks; python_rows, those of the others.
    """

    def __init__(self, state: State, tasks: Sequence):
        nv = state.robot.nv
        grav, imps, posts, sk = [], [], [], None
        for k, task in enumerate(tasks):
            if getattr(task, "_fused_by", None) is not None:  # its arrays are another controller's views
                continue
            kind = type(task)
            if kind is GravityCompensation:
                grav.append(k)
            elif kind is CartesianImpedance:
                imps.append(k)
            elif kind is JointPosture:
                posts.append(k)
            elif kind is SkeletonAvoidance and sk is None and task.custom is None:
                sk = k
            else:
                continue
            task._fused_by = self
        self.rows = sorted(grav + imps + posts + ([] if sk is None else [sk]))
        self.python_rows = [k for k in range(len(tasks)) if k not in self.rows]
        imp_tasks = [tasks[k] for k in imps]
        post_tasks = [tasks[k] for k in posts]
        for task in imp_tasks:
            state.track(task.frame_id)
        ints = np.int64
        self._impedances = imp_tasks
        self._imp_Rd, self._imp_pd = _stack(imp_tasks, "_Rd", (3, 3)), _stack(imp_tasks, "_pd", (3,))
        imp = (np.array(imps, dtype=ints), np.array([state.tracked_index(t.frame_id) for t in imp_tasks], dtype=ints),
               _stack(imp_tasks, "_Kp", (3,)), _stack(imp_tasks, "_Kr", (3,)), _stack(imp_tasks, "_zeta", (1,)),
               self._imp_Rd, self._imp_pd)
        post = (np.array(posts, dtype=ints), np.array([t.joints.size for t in post_tasks], dtype=ints),
                _stack(post_tasks, "joints", (nv,), ints), _stack(post_tasks, "_q_ref", (nv,)),
                _stack(post_tasks, "_K", (nv,)), _stack(post_tasks, "_D", (nv,)),
                _stack(post_tasks, "_critical", (1,), np.bool_))
        P, ns = len(state.pairs.names), len(state.robot.skeleton.segments)
        if sk is None:
            skel = (np.zeros(0, dtype=ints), 0, np.zeros(10), np.zeros((3, P)), np.zeros(ns), np.zeros(P),
                    np.zeros((P, 3)), np.zeros((P, 3)), np.zeros(P, dtype=np.bool_))
        else:
            code, params, given, seg_min, h, fa, fb, active = tasks[sk]._kernel_tail
            skel = (np.array([sk], dtype=ints), code, params, given, seg_min, h, fa, fb, active)
        self.record = FusedData(np.array(grav, dtype=ints), *imp, *post, *skel)
        rows, U = np.zeros((len(tasks), nv)), np.zeros(len(tasks))
        fused_tick.disable_compile(False)
        state.update_with(fused_tick, state.q.copy(), state.v.copy(), state.t, self.record, rows, U)
        fused_tick.disable_compile(True)  # other argument types raise TypeError (State.update_with converts)

    def update(self, state: State, q: np.ndarray, v: np.ndarray, t: float, rows: np.ndarray,
               U: np.ndarray) -> None:
        """``state.update(q, v, t)`` and the fused tasks' rows of rows (tasks, nv) and U (tasks,)."""
        self.set_targets(t)
        state.update_with(fused_tick, q, v, t, self.record, rows, U)

    def set_targets(self, t: float) -> None:
        """Write the impedances' moving targets at time t (s) into the stack."""
        for k, task in enumerate(self._impedances):
            if task._target_fn is not None:
                self._imp_Rd[k], self._imp_pd[k] = task.target_at(t)
