"""The orientation error of a frame task, shared by the torque mode's impedance
(:class:`wbc.tasks.CartesianImpedance`) and the velocity mode's frame tasks
(:class:`wbc.kinematic.FrameTask`, :class:`wbc.kinematic.RelativeFrameTask`): pinocchio's log3 and
its Jacobian Jlog3 of a rotation error E (docs/theory.md, "Cartesian impedance").
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

_log3, _Jlog3 = pin.log3, pin.Jlog3


def orientation_error(E: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(e, Jl) of a rotation error E (3, 3): e = log3(E) (3,), the rotation vector (rad) with
    exp3(e) = E, and Jl = Jlog3(E) (3, 3) with log3(E exp3(w)) = e + Jl w + O(|w|^2): w is E's
    rotation on its right, the frame's body angular velocity times dt for the impedance's
    E = R_d^T R, minus its world angular velocity times dt for a frame task's E = R* R^T."""
    return _log3(E), _Jlog3(E)
