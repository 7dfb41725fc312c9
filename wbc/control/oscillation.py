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
#: the controller lowers its gain bounds at most this many times a run (to a loop 4x slower: a third
#: halving left G1's wrists under-damped against their springs, 19x their speed limits where two
#: held 1.6x) ...
MAX_REDUCTIONS = 2
#: ... and at most once in this time (s), so that the lowered gains can take effect first
HOLD_OFF = 0.04


@numba.njit(cache=True, error_model="numpy")
def watch(v, history, ticks, energy, snapshot, alpha, limit2):  # pragma: no cover - compiled
    """One tick: history (2 STEP, nv) a ring of the last 2 STEP v, ticks (2,) int64 [ticks seen,
    ticks per snapshot], energy (nv,) the low-passed d2^2, snapshot (nv,) the energy at the last
    snapshot, limit2 (nv,) (THRESHOLD v_max)^2; all updated. Returns the joint whose energy is
    above its limit by the largest factor and has grown GROWTH-fold since a snapshot that was above
    a quarter of the limit, or -1 (also while the ring fills)."""
    n = history.shape[0]
    k = ticks[0] % n
    ticks[0] += 1
    if ticks[0] <= n:  # the ring fills first
        for i in range(v.shape[0]):
            history[k, i] = v[i]
        return -1
    mid = (k + n // 2) % n
    worst, joint = 1.0, -1
    for i in range(v.shape[0]):
        d2 = v[i] - 2.0 * history[mid, i] + history[k, i]
        energy[i] += alpha * (d2 * d2 - energy[i])
        history[k, i] = v[i]
        # growing from a level already a quarter of the limit's energy (half its amplitude): a
        # jerk's one-off spike, from nothing, is not an oscillation
        if energy[i] > worst * limit2[i] and energy[i] > GROWTH * snapshot[i] and snapshot[i] > 0.25 * limit2[i]:
            worst, joint = energy[i] / limit2[i], i
    if ticks[0] % ticks[1] == 0:
        for i in range(v.shape[0]):
            snapshot[i] = energy[i]
    return joint


class OscillationWatch:
    """The watch of one controller: ``update(v)`` with each measured v (nv,) returns the joint
    found oscillating, or -1 (none, or while its first 2 STEP measurements fill the ring).

    Args:
        speed_limit: (nv,) the joints' speed limits (rad/s or m/s; inf: not watched).
        period: the control period (s).
    """

    def __init__(self, speed_limit: np.ndarray, period: float):
        nv = speed_limit.shape[0]
        self.alpha = 1.0 - np.exp(-period / TIME_CONSTANT)
        self._ticks = np.array([0, max(1, int(round(TIME_CONSTANT / period)))], dtype=np.int64)
        self._energy, self._snapshot = np.zeros(nv), np.zeros(nv)
        with np.errstate(over="ignore"):  # a speed limit beyond 1e154 is not watched (inf)
            limit2 = (THRESHOLD * np.asarray(speed_limit, dtype=float)) ** 2
        self._args = (np.zeros((2 * STEP, nv)), self._ticks, self._energy, self._snapshot, self.alpha, limit2)

    def reset(self) -> None:
        """Forget the measurements."""
        self._energy[:] = 0.0
        self._snapshot[:] = 0.0
        self._ticks[0] = 0

    def update(self, v: np.ndarray) -> int:
        """One measurement v (nv,): the joint that oscillates (its d2 energy above the threshold,
        GROWTH times what it was one time constant ago, and then already above a quarter of the
        threshold's energy), or -1."""
        return watch(v, *self._args)
