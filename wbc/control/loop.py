"""The bounds the control loop puts on the tasks' gains (docs/theory.md, "Delay, noise and the
damping bound").

A term of a task with damping c and stiffness k along a direction in which the robot shows the
inertia m meets the plant through the loop's latency tau: the period (computation and zero-order
hold), the delay the controller is told, the velocity filter's lag, and a margin for the delay it
is not told. With a = (c / m) tau and w = sqrt(k / m) tau, a delayed damper alone keeps
pi / 2 - a of phase margin (45 degrees at a = pi / 4); a spring costs more: at w = 0.4 the loop
m s^2 + (c s + k) e^(-s tau) keeps about 30 degrees for 0.57 <= a <= 0.76 (the table in
docs/theory.md). Several terms act along one direction (a wrist is damped by the posture, the rotation
axes of its impedance, the joint limits and the repulsion): their rates add, so each damping term
gets a share of the budget. Every task caps its damping at max_damping_rate m; the repulsion, whose
effective mass at a light link can be tiny, also caps its spring's slope at max_stiffness_rate m
(wbc.collision.repulsion.capped_value; the tasks
whose springs the user tunes keep them, and with them their potential: the stack stays passive).
"""

from __future__ import annotations

import numpy as np

#: the number of damping terms at their cap that may act along one direction together and keep 45
#: degrees of phase margin between them
DAMPING_SHARE = 2.0
#: the largest sqrt(k / m) tau of the repulsion's spring (about 30 degrees of phase margin with its damping)
STIFFNESS_MARGIN = 0.4
#: the delay (s) beyond the one it is told that a controller's gains tolerate by default
DELAY_MARGIN = 3e-3
#: the cut-offs (Hz) of the low-passes on the external-torque estimate: what the prediction over a
#: told delay integrates (noise integrated over the delay becomes a velocity the robot does not
#: have), and what the QP reads (this tick's acceleration, where lag costs more)
EXT_CUTOFF = (5.0, 20.0)
#: the cut-off (Hz) of the observer of the external-torque estimate's error (wbc.control.observer)
OBSERVER_CUTOFF = 2.0


def loop_rates(period: float, delay: float, lag: float, margin: float) -> tuple[float, float]:
    """(max_damping_rate 1/s, max_stiffness_rate 1/s^2) for a loop of this period, told delay,
    velocity-filter lag and untold-delay margin (all s): pi / (4 DAMPING_SHARE (period + delay +
    lag + margin)) and (STIFFNESS_MARGIN / (period + lag + margin))^2. The told delay is left out of
    the stiffness bound: the controller predicts the state over it, which takes the delayed
    spring's phase lag out of the loop as far as the model is right; the damping bound keeps it
    (measured: without it, told 5 ms, Justin's wrists reach 1.3x their speed limits)."""
    damping = np.pi / (4.0 * DAMPING_SHARE * (period + delay + lag + margin))
    return float(damping), float((STIFFNESS_MARGIN / (period + lag + margin)) ** 2)
