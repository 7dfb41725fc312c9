"""A watch on the measured velocity for the oscillation of a loop slower than its gains assume
(docs/theory.md, "Delay, noise and the damping bound").

A delayed loop that has lost its phase margin oscillates near the frequency where its phase lag
reaches 180 degrees, ω ≈ π / (2 τ): 40-80 Hz for a total latency τ of 3-6 ms, against a few hertz
for anything a task or a person does. The watch low-passes, joint by joint, the square of the
velocity's second difference over STEP ticks, d2 = v_k - 2 v_(k-STEP) + v_(k-2 STEP), which passes a
motion at ω with the gain (2 sin(STEP ωT / 2))^2 (STEP = 3 at 1 kHz: 1.14 at 60 Hz, 0.54 at 40 Hz,
0.035 at 10 Hz, 0.0014 at 2 Hz) and a constant acceleration not at all; white velocity noise of
sigma gives sqrt(6) sigma. A joint oscillates when the root of that mean exceeds THRESHOLD times its
speed limit (a 60 Hz oscillation of 0.1 of the speed limit, a 40 Hz one of 0.2; a 10 Hz swing at the
full speed limit reads 0.025, 0.01 rad/s of noise 0.025 rad/s) and grows: GROWTH times its energy one
time constant earlier, when it was already half the threshold's amplitude, so that neither the
ringing of a well-damped joint after a push nor the one-off spike of a jerk counts.
"""

from __future__ import annotations

import numba
import numpy as np

#: the root mean square of d2 (a fraction of each joint's speed limit) that counts as an oscillation
THRESHOLD = 0.08
#: the second difference's step (ticks)
STEP = 3
#: the low-pass's time constant (s): about two periods of a 60 Hz oscillation
TIME_CONSTANT = 0.03
#: an oscillation grows: its energy is this many times what it was one time constant before (a
#: ringing that decays after a push is not one)
GROWTH = 2.0
#: the controller lowers its gain bounds at most this many times a run (to a loop 8x slower) ...
MAX_REDUCTIONS = 3
#: ... and at most once in this time (s), so that the lowered gains can take effect first
HOLD_OFF = 0.04


@numba.njit(cache=True, error_model="numpy")
def watch(v, history, k, energy, alpha, limit2):  # pragma: no cover - compiled
    """One tick: history (2 STEP, nv) the last 2 STEP v, a ring whose oldest row is k (overwritten
    with v), energy (nv,) the low-passed d2^2 (updated), limit2 (nv,) (THRESHOLD v_max)^2. Returns
    the joint whose energy is above its limit by the largest factor, or -1."""
    n = history.shape[0]
    mid = (k + n // 2) % n
    worst, joint = 1.0, -1
    for i in range(v.shape[0]):
        d2 = v[i] - 2.0 * history[mid, i] + history[k, i]
        energy[i] += alpha * (d2 * d2 - energy[i])
        history[k, i] = v[i]
        if energy[i] > worst * limit2[i]:
            worst, joint = energy[i] / limit2[i], i
    return joint


class OscillationWatch:
    """The watch of one controller: ``update(v)`` with each measured v (nv,) returns the joint
    found oscillating, or -1 (none, or within the first two ticks).

    Args:
        speed_limit: (nv,) the joints' speed limits (rad/s or m/s; inf: not watched).
        period: the control period (s).
    """

    def __init__(self, speed_limit: np.ndarray, period: float):
        nv = speed_limit.shape[0]
        self.alpha = 1.0 - np.exp(-period / TIME_CONSTANT)
        self._limit2 = (THRESHOLD * np.asarray(speed_limit, dtype=float)) ** 2
        self._history, self._energy = np.zeros((2 * STEP, nv)), np.zeros(nv)
        self._snapshot = np.zeros(nv)  # the energy one time constant ago
        self._every = max(1, int(round(TIME_CONSTANT / period)))
        self._ticks = 0

    def reset(self) -> None:
        """Forget the measurements."""
        self._energy[:] = 0.0
        self._snapshot[:] = 0.0
        self._ticks = 0

    def update(self, v: np.ndarray) -> int:
        """One measurement v (nv,): the joint that oscillates (its d2 energy above the threshold,
        GROWTH times what it was one time constant ago, and then already above a quarter of the
        threshold's energy), or -1."""
        n = self._history.shape[0]
        k = self._ticks % n
        self._ticks += 1
        if self._ticks <= n:  # the ring fills first
            self._history[k] = v
            return -1
        joint = int(watch(v, self._history, k, self._energy, self.alpha, self._limit2))
        snap = self._snapshot[joint] if joint >= 0 else 0.0
        # growing from a level already a quarter of the limit's energy (half its amplitude): a
        # jerk's one-off spike, from nothing, is not an oscillation
        grown = joint >= 0 and self._energy[joint] > GROWTH * snap and snap > 0.25 * self._limit2[joint]
        if self._ticks % self._every == 0:
            self._snapshot[:] = self._energy
        return joint if grown else -1
