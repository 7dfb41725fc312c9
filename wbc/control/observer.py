"""The error of the external-torque estimate, observed from the measured motion (docs/theory.md,
"Delay, noise and the damping bound").

Between two measurements the plant obeys M (v_k - v_(k-1)) / T = tau + tau_ext - h, tau the torque
that was applied over that period. With the estimate's tau_ext in its place, the residual

    r = M (v_k - v_(k-1)) / T - (tau + tau_ext_est - h)

is the negative of the estimate's error (its bias), plus model errors and the velocity noise; a
first-order low-pass at a few hertz keeps the bias and the slow model errors and averages the noise
out. The controller adds the estimate to tau_ext where it predicts with it, so that a biased joint
torque sensor no longer predicts a motion the robot does not make.
"""

from __future__ import annotations

import numpy as np


class EstimateError:
    """The low-passed residual (nv,) N m between the measured motion and the motion the applied
    torques and the external-torque estimate predict.

    Args:
        nv: velocity coordinates.
        period: the control period T (s) between two measurements.
        cutoff: the low-pass's cut-off (Hz).
    """

    def __init__(self, nv: int, period: float, cutoff: float):
        self.period = period
        self.alpha = 1.0 - np.exp(-2.0 * np.pi * cutoff * period)
        self.value = np.zeros(nv)  #: the estimate (nv,) N m: add it to tau_ext
        self._v_last = np.zeros(nv)
        self._started = False
        self._r = np.zeros(nv)

    def reset(self) -> None:
        """Forget the estimate and the last measurement."""
        self.value[:] = 0.0
        self._started = False

    def update(self, M: np.ndarray, nle: np.ndarray, v: np.ndarray, applied: np.ndarray | None,
               tau_ext: np.ndarray) -> np.ndarray:
        """One measurement: M (nv, nv) and nle (nv,) at it, its velocity v (nv,), the torque
        ``applied`` (nv,) N m over the period since the last one (None: not known yet) and the
        external-torque estimate tau_ext (nv,) for that period. Returns the estimate (a view)."""
        if self._started and applied is not None:
            r = np.dot(M, v - self._v_last, out=self._r)
            r /= self.period
            r -= applied
            r -= tau_ext
            r += nle
            self.value += self.alpha * (r - self.value)
        self._v_last[:] = v
        self._started = True
        return self.value
