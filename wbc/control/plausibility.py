"""Per-sample plausibility of the controller's measurements (docs/robustness.md, "Plausibility").

A sensor glitch is a finite number far outside what the robot can do: an encoder's q past its joint
limits, a velocity of 1e155 rad/s, a torque estimate of 1e300 N m. Such a sample, filtered or
integrated over the delay, would steer the torque for hundreds of ticks. Each sample of q, v and
tau_ext is checked entry by entry against :class:`Plausibility`'s bounds; an implausible entry is
HELD: the quantity's last plausible value of that entry is used instead (at the first tick of a
run: the neutral posture, zero velocity, zero external torque), so the velocity filter and the
prediction over the delay never see the glitch. The controller flags and counts it. An entry that
stays implausible for more than ``max_held_ticks`` ticks in a row is no glitch: it is then TAKEN
as measured (flagged and counted too), so that a real motion beyond the bounds (a loop gone
unstable) is not hidden from the controller for ever.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

from wbc.checks import integer, numbers

#: rad or m: q may lie this far beyond a joint's limits ... (the limits are soft in simulation:
#: the master/slave experiment's yielding wrist goes 0.8 rad past its limit in sum mode)
Q_MARGIN = 1.0
Q_MARGIN_FRACTION = 0.5  #: ... or this fraction of its range, whichever is larger
#: |v| may reach this multiple of each joint's speed limit ... (a glitch detector, not a speed limit:
#: simulated runs of the test suite reach 13x Justin's URDF limits undamped, 9x at the start of the
#: master/slave experiment and 25x for two ticks with a biased tau_ext; holding such real samples
#: feeds the damping a wrong velocity, and that run then diverged)
V_RATIO = 100.0
V_FLOOR = 10.0  #: ... or this speed (rad/s or m/s), whichever is larger (PR2's torso lift: 0.013 m/s)
TAU_EXT_RATIO = 10.0  #: |tau_ext| may reach this multiple of each joint's effort limit (an impact can exceed it) ...
TAU_EXT_FLOOR = 10.0  #: ... or this torque (N m or N), whichever is larger
MAX_HELD_TICKS = 2  #: an entry is held for at most this many ticks in a row, then taken as measured
HELD, TAKEN = 1, 2  #: the codes of :attr:`Held.bad`: held this tick; implausible but taken (held too long)


@dataclass(frozen=True, slots=True)
class Plausibility:
    """The bounds of a plausible sample (the controller's ``plausibility``); inf turns a check off.

    Attributes:
        q_margin: q (rad or m) may lie up to max(q_margin, q_margin_fraction x range) beyond a
            1-DoF joint's limits; >= 0. Coordinates without limits are only checked to be finite.
        q_margin_fraction: see q_margin; >= 0.
        v_ratio: |v_i| may reach max(v_ratio x joint i's speed limit, v_floor); >= 1. A URDF's
            speed limit can be far below what the joint does when pushed or when it settles under
            gravity (PR2's torso lift: 0.013 m/s), hence the floor.
        v_floor: rad/s or m/s, >= 0; see v_ratio.
        tau_ext_ratio: |tau_ext_i| may reach max(tau_ext_ratio x joint i's effort limit,
            tau_ext_floor); >= 1.
        tau_ext_floor: N m or N, >= 0; see tau_ext_ratio.
        max_held_ticks: an implausible entry is held for at most this many ticks in a row, then
            taken as measured (an integer >= 0; 0 flags and counts without holding).
    """

    q_margin: float = Q_MARGIN
    q_margin_fraction: float = Q_MARGIN_FRACTION
    v_ratio: float = V_RATIO
    v_floor: float = V_FLOOR
    tau_ext_ratio: float = TAU_EXT_RATIO
    tau_ext_floor: float = TAU_EXT_FLOOR
    max_held_ticks: int = MAX_HELD_TICKS

    def __post_init__(self):
        integer("max_held_ticks", self.max_held_ticks)
        for name, low in (("q_margin", 0.0), ("q_margin_fraction", 0.0), ("v_ratio", 1.0), ("v_floor", 0.0),
                          ("tau_ext_ratio", 1.0), ("tau_ext_floor", 0.0)):
            value = getattr(self, name)
            arr = numbers(name, value, f"a number >= {low:g} or inf")
            if arr.ndim != 0 or not float(arr) >= low:  # NaN fails too
                raise ValueError(f"{name} must be a single number >= {low:g} (inf: no check), got {value!r}")
            object.__setattr__(self, name, float(arr))


@numba.njit(cache=True)
def hold(x, lower, upper, last, bad, run, max_run):  # pragma: no cover - compiled
    """The check of one sample x (n,): -1 (nothing written) if x's shape is not (n,) or an entry is
    not finite; else the number of entries outside [lower, upper]. Such an entry is held (bad[i] =
    HELD, last[i] kept) while run[i], its implausible ticks in a row, is at most max_run, and taken
    after that (bad[i] = TAKEN); every other entry is taken (last[i] = x[i]; bad[i], run[i] = 0).
    The sample to use is ``last``."""
    n = last.shape[0]
    if x.shape[0] != n:
        return -1
    for i in range(n):
        if not np.isfinite(x[i]):
            return -1
    count = 0
    for i in range(n):
        if lower[i] <= x[i] <= upper[i]:
            last[i] = x[i]
            bad[i] = 0
            run[i] = 0
        else:
            count += 1
            run[i] += 1
            if run[i] > max_run:
                last[i] = x[i]
                bad[i] = 2
            else:
                bad[i] = 1
    return count


class Held:
    """The last plausible sample (n,) of one measured quantity, and its bounds.

    Args:
        name: the argument's name ("q", "v", "tau_ext").
        lower, upper: (n,) the plausible range of each entry.
        first: (n,) the value held before any plausible sample (neutral posture, zeros).
        what: the rule the bounds express, for the fallback text.
        max_held_ticks: the most ticks in a row an entry is held (:class:`Plausibility`).
    """

    def __init__(self, name: str, lower: np.ndarray, upper: np.ndarray, first: np.ndarray, what: str,
                 max_held_ticks: int = MAX_HELD_TICKS):
        self.name, self.what = name, what
        self.lower, self.upper = np.array(lower, dtype=float), np.array(upper, dtype=float)
        self.first = np.array(first, dtype=float)
        self.last = self.first.copy()  #: the sample to use: this tick's plausible entries, held ones elsewhere
        self.bad = np.zeros(self.last.shape, dtype=np.int64)  #: per entry at the last check: 0, HELD or TAKEN
        self.run = np.zeros(self.last.shape, dtype=np.int64)  #: per entry: implausible ticks in a row
        self.max_run = max_held_ticks
        self.count = 0  #: checks that found an implausible entry since the last reset

    def check(self, x: np.ndarray) -> int:
        """:func:`hold` on x, a float64 contiguous array (numba raises TypeError for others)."""
        k = hold(x, self.lower, self.upper, self.last, self.bad, self.run, self.max_run)
        if k > 0:
            self.count += 1
        return k

    def reset(self) -> None:
        """A new run: hold the first value again until a plausible sample comes; the count restarts."""
        self.last[:] = self.first
        self.bad[:] = 0
        self.run[:] = 0
        self.count = 0

    def describe(self, names: list[str]) -> str:
        """The fallback text of the last check that held entries (names: one per entry)."""
        held = [names[i] for i in np.flatnonzero(self.bad == HELD)]
        taken = [names[i] for i in np.flatnonzero(self.bad == TAKEN)]
        out = []
        if held:
            out.append(f"{self.name} implausible at {held} ({self.what}): the last plausible sample held")
        if taken:
            out.append(f"{self.name} implausible at {taken} ({self.what}) for more than {self.max_run} ticks in a "
                       "row: taken as measured")
        return "; ".join(out)


def q_bounds(lower: np.ndarray, upper: np.ndarray, p: Plausibility) -> tuple[np.ndarray, np.ndarray]:
    """The plausible range (nq,) of q: the limits widened by max(q_margin, q_margin_fraction x range);
    -inf/inf where a coordinate has no limits."""
    with np.errstate(invalid="ignore"):  # inf - inf for coordinates without limits
        margin = np.maximum(p.q_margin, p.q_margin_fraction * (upper - lower))
    margin = np.where(np.isfinite(lower) & np.isfinite(upper), margin, np.inf)
    return lower - margin, upper + margin


def symmetric(limit: np.ndarray, ratio: float, floor: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """The range +-max(ratio x limit, floor) (n,); inf where the limit is none."""
    with np.errstate(over="ignore", invalid="ignore"):  # 3 x pinocchio's 1.8e308 "none"; inf x ratio
        hi = np.where(np.isfinite(limit), np.maximum(ratio * np.asarray(limit, dtype=float), floor), np.inf)
    hi = np.where(np.isnan(hi), np.inf, hi)
    return -hi, hi


def compile_hold() -> None:
    """Compile :func:`hold` (or load it from numba's cache) for float64 arrays, then refuse other
    types with TypeError, so that the caller converts them (as :meth:`wbc.state.State.update` does)."""
    x, i = np.zeros(1), np.zeros(1, dtype=np.int64)
    hold(x, x, x, x.copy(), i, i.copy(), 0)
    hold.disable_compile()
