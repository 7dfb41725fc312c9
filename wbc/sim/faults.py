"""What a real robot does to its controller, for :class:`wbc.Simulator` (``faults=Faults(...)``).

The plant is simulated exactly; the faults sit between it and the controller:

- ``delay`` (s): the controller computes from the measurement taken ``delay`` earlier (rounded to
  whole ticks; the loop's own one-tick latency of the semi-implicit step comes on top);
- ``q_noise`` (rad or m), ``v_noise`` (rad/s or m/s): white Gaussian noise on each measured
  coordinate (q through ``Robot.integrate``, so it stays on the joints' manifold);
- ``tau_ext_bias`` (N m, a number or one per joint), ``tau_ext_noise`` (N m): the error of the joint
  torque sensors' external-torque estimate that the QP mode reads;
- ``drive_limit``: the drives deliver at most this fraction of the effort limits (1: the limits);
- ``drop``: the probability that a tick's command is lost; the drives then hold the last torque.

Draws come from ``numpy.random.default_rng(seed)``, so a run is reproducible.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np

from wbc.checks import integer, scalar
from wbc.model.robot import Robot


@dataclass(frozen=True)
class Faults:
    """The faults of one simulation (see the module docstring); all default to none."""

    delay: float = 0.0
    q_noise: float = 0.0
    v_noise: float = 0.0
    tau_ext_bias: float | tuple = 0.0
    tau_ext_noise: float = 0.0
    drive_limit: float = 1.0
    drop: float = 0.0
    seed: int = 0

    def __post_init__(self):
        for name in ("delay", "q_noise", "v_noise", "tau_ext_noise"):
            scalar(f"Faults.{name}", getattr(self, name))
        try:
            bias = np.asarray(self.tau_ext_bias, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(f"Faults.tau_ext_bias must be a number or one per joint (N m), "
                             f"got {self.tau_ext_bias!r}") from None
        if bias.ndim > 1 or not np.all(np.isfinite(bias)):
            raise ValueError(f"Faults.tau_ext_bias must be finite, a number or one per joint (N m), "
                             f"got {self.tau_ext_bias!r}")
        limit = scalar("Faults.drive_limit", self.drive_limit)
        if not 0.0 < limit <= 1.0:
            raise ValueError(f"Faults.drive_limit must be in (0, 1], got {self.drive_limit!r}")
        drop = scalar("Faults.drop", self.drop)
        if not drop < 1.0:
            raise ValueError(f"Faults.drop must be in [0, 1), got {self.drop!r}")
        integer("Faults.seed", self.seed, 0)

    @property
    def measurement_exact(self) -> bool:
        """The controller sees the plant's state as it is (no delay, no noise on q and v)."""
        return self.delay == 0.0 and self.q_noise == 0.0 and self.v_noise == 0.0


class Sensors:
    """The measurement chain of one run: delays and corrupts (q, v) and the external-torque
    estimate as :class:`Faults` says."""

    def __init__(self, robot: Robot, faults: Faults, dt: float):
        self.robot, self.faults = robot, faults
        self.rng = np.random.default_rng(faults.seed)
        self.ticks = int(round(faults.delay / dt))  #: the delay in whole ticks
        self._history: deque = deque(maxlen=self.ticks + 1)
        bias = np.asarray(faults.tau_ext_bias, dtype=float)
        if bias.ndim == 1 and bias.shape != (robot.nv,):
            raise ValueError(f"Faults.tau_ext_bias must be a number or ({robot.nv},) N m, got shape {bias.shape}")
        self._bias = np.broadcast_to(bias, (robot.nv,)).copy()
        self.drive_limit = faults.drive_limit * robot.torque_limit

    def measure(self, t: float, q: np.ndarray, v: np.ndarray, tau_ext: np.ndarray) -> tuple:
        """(t, q, v, tau_ext) as the controller receives them at this tick: the measurement of
        ``ticks`` ticks ago (the oldest one during the first ticks), with noise."""
        f, nv = self.faults, self.robot.nv
        qm = q if f.q_noise == 0.0 else self.robot.integrate(q, f.q_noise * self.rng.standard_normal(nv))
        vm = v if f.v_noise == 0.0 else v + f.v_noise * self.rng.standard_normal(nv)
        est = tau_ext + self._bias
        if f.tau_ext_noise:
            est = est + f.tau_ext_noise * self.rng.standard_normal(nv)
        self._history.append((t, qm.copy(), vm.copy(), est))
        return self._history[0]

    def dropped(self) -> bool:
        """Whether this tick's command is lost."""
        return self.faults.drop > 0.0 and self.rng.random() < self.faults.drop

