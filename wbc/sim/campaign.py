"""Monte Carlo push campaigns: randomised pushes on a robot, each simulated under a controller, and
what every run did (contact, worst clearance, the force at first contact, peak speed and torque
against the limits).

Three kinds of push, as a person in the workspace gives them, each a :class:`HumanPush` of a
random force between the bounds, aimed at a randomly displaced point:

- ``"tcp_through_arm"``: an arm's TCP dragged through the other arm's forearm (at the neutral
  posture) and 0.1 m beyond it;
- ``"hand_into_torso"``: an arm's TCP dragged into the torso;
- ``"elbow_into_torso"``: an arm's elbow (the frame of its middle joint) dragged into the torso.

The torso point is the middle of the skeleton's segments that belong to no arm. Every run's seed
is recorded, so any run can be replayed alone.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from wbc.checks import choice, positive
from wbc.control.controller import MODES, Controller
from wbc.control.priority import segment_arms
from wbc.model.robot import Robot
from wbc.sim.scenarios import HumanPush, justin_stack
from wbc.sim.simulator import Simulator

KINDS = ("tcp_through_arm", "hand_into_torso", "elbow_into_torso")


@dataclass(frozen=True)
class Push:
    """One randomised push: its kind, the pushed frame, the target (world, m), the force (N), the
    seed it was drawn from."""

    kind: str
    frame: str
    target: tuple[float, float, float]
    force: float
    seed: int


@dataclass(frozen=True)
class Outcome:
    """What one run did: min_clearance (m) over every tick and pair; contact: a capsule touched
    (min_clearance <= 0); contact_force: the push's force (N) at the first tick of contact, or
    nan; speed, torque: peak |v| / vmax and commanded |tau| / effort over the joints; beyond: the
    deepest excursion past a position limit (rad or m); fallbacks: ticks with a fallback."""

    push: Push
    mode: str
    min_clearance: float
    contact: bool
    contact_force: float
    speed: float
    torque: float
    beyond: float
    fallbacks: int


def _points(robot: Robot) -> tuple[dict[str, np.ndarray], np.ndarray, dict[str, str], dict[str, np.ndarray]]:
    """At the neutral posture: the middle of each arm's forearm segment (its last-but-one segment),
    the torso point, each arm's elbow frame and its TCP's position."""
    model = robot.model
    data = model.createData()
    pin.framesForwardKinematics(model, data, robot.full(robot.neutral()))
    seg_arm = segment_arms(robot)
    mids = {}
    for k, seg in enumerate(robot.skeleton.segments):
        M = data.oMf[model.getFrameId(seg.frame)]
        mids[k] = M.act(0.5 * (np.asarray(seg.a) + np.asarray(seg.b)))
    torso = [mids[k] for k in mids if not seg_arm[k]]
    if not torso:
        raise ValueError("the skeleton has no segment outside the arms: no torso to push into")
    fore, elbow, tcp = {}, {}, {}
    for arm, spec in robot.arms.items():
        tcp[arm] = data.oMf[robot.frame_id(spec.tcp)].translation.copy()
        own = [k for k in mids if seg_arm[k] == arm]
        if len(own) < 2:
            raise ValueError(f"arm {arm!r} has fewer than two segments: no forearm to push through")
        fore[arm] = mids[own[-2]]
        elbow[arm] = robot.joint_names[spec.joints[len(spec.joints) // 2]]
    return fore, np.mean(torso, axis=0), elbow, tcp


def draw_pushes(robot: Robot, n: int, seed: int = 0, forces: tuple[float, float] = (40.0, 200.0),
                kinds: tuple[str, ...] = KINDS, spread: float = 0.05) -> list[Push]:
    """n pushes, kinds in turn, arms alternating; push k is drawn from seed + k (force uniform
    in ``forces`` N, target displaced uniformly by up to ``spread`` m per axis)."""
    if len(robot.arms) < 2:
        raise ValueError(f"robot must have two arms for the campaign's pushes, has {list(robot.arms)}")
    for kind in kinds:
        choice("kinds", kind, KINDS)
    lo, hi = forces
    if not 0 < lo <= hi:
        raise ValueError(f"forces must be (low, high) with 0 < low <= high N, got {forces!r}")
    fore, torso, elbow, tcp = _points(robot)
    arms = list(robot.arms)
    out = []
    for k in range(n):
        rng = np.random.default_rng(seed + k)
        kind, arm = kinds[k % len(kinds)], arms[(k // len(kinds)) % 2]
        other = arms[1 - arms.index(arm)]
        if kind == "tcp_through_arm":
            frame = robot.arms[arm].tcp
            through = fore[other] - tcp[arm]
            target = fore[other] + 0.1 * through / np.linalg.norm(through)
        elif kind == "hand_into_torso":
            frame, target = robot.arms[arm].tcp, torso
        else:
            frame, target = elbow[arm], torso
        target = target + rng.uniform(-spread, spread, 3)
        out.append(Push(kind, frame, tuple(float(x) for x in target), float(rng.uniform(lo, hi)), seed + k))
    return out


class _ContactWatch:
    """A zero disturbance that records the push's force at the first tick with a clearance <= 0."""

    name = "contact_watch"

    def __init__(self, push: HumanPush, nv: int):
        self.push, self.force, self._zero = push, np.nan, np.zeros(nv)

    def __call__(self, t: float, state) -> np.ndarray:
        if np.isnan(self.force) and state.pairs.clearance.min() <= 0.0:
            self.force = float(np.linalg.norm(self.push.last_force))
        return self._zero


def run_push(robot: Robot, push: Push, mode: str = "sum", duration: float = 1.5,
             make_controller: Callable[[Robot, str], Controller] = justin_stack, **sim) -> Outcome:
    """Simulate one push (ramp 0.2 s from t = 0.1 s, held to duration - 0.2 s) under
    ``make_controller(robot, mode)`` (default: :func:`wbc.sim.scenarios.justin_stack`); ``sim``:
    further :class:`wbc.Simulator` arguments (faults, ...)."""
    choice("mode", mode, MODES)
    duration = positive("duration", duration)
    hp = HumanPush(push.frame, push.target, stiffness=2000.0, max_force=push.force, start=0.1,
                   duration=max(duration - 0.3, 0.2), damping=20.0, ramp=0.2)
    watch = _ContactWatch(hp, robot.nv)
    ctrl = make_controller(robot, mode)
    log = Simulator(robot, ctrl, **sim).run(duration, disturbance=[hp, watch], record=())
    pk = log.peaks
    return Outcome(push, mode, log.min_clearance, log.min_clearance <= 0.0, watch.force, float(pk.speed.max()),
                   float(pk.command.max()), float(pk.beyond.max()), pk.fallbacks)


def summary(outcomes: list[Outcome]) -> dict:
    """Runs, contacts, worst clearance (m) and its seed, the smallest force at first contact (N),
    peak speed and torque ratios and the deepest excursion past a limit, over the outcomes."""
    if not outcomes:
        raise ValueError("outcomes must not be empty")
    worst = min(outcomes, key=lambda o: o.min_clearance)
    forces = [o.contact_force for o in outcomes if o.contact]
    return {"runs": len(outcomes), "contacts": sum(o.contact for o in outcomes),
            "worst_clearance": worst.min_clearance, "worst_seed": worst.push.seed,
            "first_contact_force": min(forces) if forces else None,
            "speed": max(o.speed for o in outcomes), "torque": max(o.torque for o in outcomes),
            "beyond": max(o.beyond for o in outcomes), "fallback_ticks": sum(o.fallbacks for o in outcomes)}
