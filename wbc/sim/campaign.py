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
is recorded, so any run can be replayed alone (:func:`push_log`).

Each push carries its *resist ratio* (:func:`resist_ratio`): whether the robot's drives can hold
it at the neutral posture. A push is **resistible** when ratio <= 1 and **overpowering** when
ratio > 1. Each run also measures the ratio along its way (:attr:`Outcome.path_ratio`: at every
tick's configuration, with the push's force of that tick, up to the first contact): a push the
drives hold at neutral can drag the arm where they no longer can (Baxter's elbow pulled down to
its pedestal needs up to 1.9x the shoulder's effort there). The summaries and the report
(:mod:`wbc.sim.campaign_report`) keep the three groups apart (:data:`GROUPS`), since no controller
can keep a push the drives cannot hold from moving the robot.

:func:`run_campaign` runs a campaign at scale: on local processes by default, or on a Dask
cluster (``dask.distributed``, the optional extra ``campaign``); every outcome is appended to a
JSONL file as it finishes, so a campaign that was interrupted resumes where it stopped.
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import hashlib
import json
import math
import multiprocessing
import os
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin
from tqdm import tqdm

import wbc.robots
from wbc.checks import choice, finite, integer, output_file, positive
from wbc.control.controller import MODES, Controller
from wbc.control.priority import segment_arms
from wbc.model.robot import Robot
from wbc.sim.scenarios import HumanPush, arm_stack
from wbc.sim.simulator import Log, Simulator

KINDS = ("tcp_through_arm", "hand_into_torso", "elbow_into_torso")
#: resist ratio <= 1 at neutral and along the run; <= 1 at neutral but > 1 in a configuration the
#: push took the arm to (:attr:`Outcome.path_ratio`); > 1 at neutral (see :func:`resist_ratio`)
GROUPS = ("resistible", "overpowering_on_the_way", "overpowering")


@dataclass(frozen=True)
class Push:
    """One randomised push: its kind, the pushed frame, the target (world, m), the force (N), the
    seed it was drawn from, and its resist ratio (:func:`resist_ratio`; nan when not rated)."""

    kind: str
    frame: str
    target: tuple[float, float, float]
    force: float
    seed: int
    resist_ratio: float = math.nan

    @property
    def group(self) -> str:
        """"resistible" (resist ratio <= 1), "overpowering" (> 1) or "unrated" (nan)."""
        return resist_group(self.resist_ratio)


@dataclass(frozen=True)
class Outcome:
    """What one run did: min_clearance (m) over every tick and pair; contact: a capsule touched
    (min_clearance <= 0); contact_force: the push's force (N) at the first tick of contact, or
    nan; speed, torque: peak |v| / vmax and commanded |tau| / effort over the joints; beyond: the
    deepest excursion past a position limit (rad or m); fallbacks: ticks with a fallback; robot:
    the robot's name (or, from :func:`run_campaign`, the name or robot.toml path it was given);
    d_start: the avoidance distance (m) of the controller, nan if none; duration: simulated (s);
    path_ratio: the resist ratio along the run (:func:`resist_ratio`'s terms at every tick's
    configuration with the push's force of that tick, up to the first contact), nan if not
    measured."""

    push: Push
    mode: str
    min_clearance: float
    contact: bool
    contact_force: float
    speed: float
    torque: float
    beyond: float
    fallbacks: int
    robot: str = ""
    d_start: float = math.nan
    duration: float = math.nan
    path_ratio: float = math.nan

    @property
    def resist_ratio(self) -> float:
        """The push's resist ratio (:func:`resist_ratio`)."""
        return self.push.resist_ratio

    @property
    def group(self) -> str:
        """The run's group: the push's ("overpowering" or "unrated") when it is not resistible at
        neutral, else "overpowering_on_the_way" when its path ratio exceeds 1, else "resistible"."""
        group = self.push.group
        if group == GROUPS[0] and self.path_ratio > 1.0:
            return GROUPS[1]
        return group

    def to_dict(self) -> dict:
        """A flat record of named fields (the push's and the outcome's), JSON-ready: nan is None,
        +-inf the strings "inf" and "-inf"; :meth:`from_dict` reads it back equal."""
        p = self.push
        out = {"robot": self.robot, "mode": self.mode, "seed": p.seed, "kind": p.kind, "frame": p.frame,
               "target": [_out(x) for x in p.target], "force": _out(p.force), "resist_ratio": _out(p.resist_ratio)}
        for name in ("min_clearance", "contact_force", "speed", "torque", "beyond", "d_start", "duration",
                     "path_ratio"):
            out[name] = _out(getattr(self, name))
        out["contact"], out["fallbacks"] = bool(self.contact), int(self.fallbacks)
        return out

    @classmethod
    def from_dict(cls, record: dict) -> Outcome:
        """The Outcome of a :meth:`to_dict` record (other keys, such as a JSONL line's "campaign",
        are ignored). Raises ValueError naming a missing or malformed field."""
        try:
            push = Push(str(record["kind"]), str(record["frame"]), tuple(_in(x) for x in record["target"]),
                        _in(record["force"]), int(record["seed"]), _in(record.get("resist_ratio")))
            return cls(push, str(record["mode"]), _in(record["min_clearance"]), bool(record["contact"]),
                       _in(record["contact_force"]), _in(record["speed"]), _in(record["torque"]),
                       _in(record["beyond"]), int(record["fallbacks"]), str(record.get("robot", "")),
                       _in(record.get("d_start")), _in(record.get("duration")), _in(record.get("path_ratio")))
        except KeyError as exc:
            raise ValueError(f"outcome record: no field {exc.args[0]!r}") from None
        except (TypeError, ValueError) as exc:
            raise ValueError(f"outcome record: a malformed field ({exc})") from None

    def same(self, other: Outcome) -> bool:
        """Whether two outcomes hold the same values (nan equal to nan, unlike ``==``)."""
        return self.to_dict() == other.to_dict()


def _out(x: float) -> float | str | None:
    """A float for JSON: nan -> None, +-inf -> "inf"/"-inf"."""
    x = float(x)
    if math.isnan(x):
        return None
    return x if math.isfinite(x) else ("inf" if x > 0 else "-inf")


def _in(x) -> float:
    """The float of a JSON value written by :func:`_out`."""
    return math.nan if x is None else float(x)


def resist_group(ratio: float) -> str:
    """"resistible" for a resist ratio <= 1, "overpowering" for > 1, "unrated" for nan."""
    return "unrated" if math.isnan(ratio) else GROUPS[0] if ratio <= 1.0 else GROUPS[2]


def _holding_torques(robot: Robot, push: Push) -> tuple[np.ndarray, np.ndarray]:
    """(a, b) (nv,): at the neutral posture, |J_f^T u|, the static torque per newton of the push
    along u, the unit vector from the pushed frame's origin to the target, and |g|, the gravity
    torque (see :func:`resist_ratio`)."""
    model, data = robot.model, robot.model.createData()
    q = robot.full(robot.neutral())
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    fid = robot.frame_id(push.frame)
    J = pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)[:3] @ robot.coupling
    g = robot.coupling.T @ pin.computeGeneralizedGravity(model, data, q)
    d = np.asarray(push.target, dtype=float) - data.oMf[fid].translation
    n = np.linalg.norm(d)
    u = d / n if n > 0 else np.zeros(3)
    return np.abs(J.T @ u), np.abs(g)


def resist_ratio(robot: Robot, push: Push) -> float:
    """Whether the robot's drives can resist the push: the rule of the campaigns.

    At the neutral posture q0, with F = force * u, u the unit vector from the pushed frame's origin
    to the target (world axes), J_f the frame's linear Jacobian (3, nv; world axes, the robot's
    independent coordinates) and g the gravity torque (nv,), the static torque joint i must give to
    hold the push is |J_f^T F|_i + |g_i|, and the ratio is max_i (|J_f^T F|_i + |g_i|) / effort_i
    over the joints with an effort limit. The push is *within what the drives can resist*
    (resistible) when the ratio is <= 1, *beyond it* (overpowering) when > 1."""
    if not robot.nv:
        return 0.0
    a, b = _holding_torques(robot, push)
    return _holding_ratio(push.force * a, b, robot.torque_limit)


def _holding_ratio(load: np.ndarray, gravity: np.ndarray, limit: np.ndarray) -> float:
    """max_i (|load_i| + |gravity_i|) / limit_i: the share of its effort limit (nv,) the joint that
    works hardest needs to hold a push whose static torque is load (nv,) N m against the gravity
    torque (nv,) N m (the terms of :func:`resist_ratio` and of :attr:`Outcome.path_ratio`)."""
    return float(np.max((np.abs(load) + np.abs(gravity)) / limit))


def within_drives(robot: Robot, push: Push, share: float = 1.0) -> Push:
    """The push with its force capped so that holding it takes at most share of what every drive
    has left after gravity: min_i share (effort_i - |g_i|) / |J_f^T u|_i over the joints the push
    loads (:func:`resist_ratio`'s terms; share 1 caps at a resist ratio of 1); 0 N where gravity
    alone takes a loaded joint's whole effort. share 0.5 leaves half of it to the avoidance, as
    :func:`wbc.sim.scenarios.resistible_force` does. Its resist ratio is recorded (<= 1)."""
    share = finite("share", share)
    if not 0.0 < share <= 1.0:
        raise ValueError(f"share must be in (0, 1] (of the drives' effort left after gravity), got {share!r}")
    a, b = _holding_torques(robot, push)
    loaded = a > 1e-12
    spare = share * (robot.torque_limit - b)
    largest = float(np.min(spare[loaded] / a[loaded])) if loaded.any() else np.inf
    capped = dataclasses.replace(push, force=float(min(push.force, max(largest, 0.0))))
    return dataclasses.replace(capped, resist_ratio=resist_ratio(robot, capped))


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
                kinds: tuple[str, ...] = KINDS, spread: float = 0.05, within: float | None = None) -> list[Push]:
    """n pushes, kinds in turn, arms alternating; push k is drawn from seed + k (force uniform
    in ``forces`` N, target displaced uniformly by up to ``spread`` m per axis); each with its
    resist ratio (:func:`resist_ratio`). within: None, or a share in (0, 1]: each force capped so
    that holding it takes at most that share of what every drive has left after gravity
    (:func:`within_drives`; 0.5 leaves half of it to the avoidance)."""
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
        push = Push(kind, frame, tuple(float(x) for x in target), float(rng.uniform(lo, hi)), seed + k)
        rated = dataclasses.replace(push, resist_ratio=resist_ratio(robot, push))
        out.append(rated if within is None else within_drives(robot, push, within))
    return out


class _ContactWatch:
    """A zero disturbance that records the push's force at the first tick with a clearance <= 0,
    and the resist ratio along the run up to that tick (:attr:`Outcome.path_ratio`): max_i
    (|J_f^T f|_i + |g_i|) / effort_i at the tick's configuration with the push's force f of the
    tick (the push runs before the watch)."""

    name = "contact_watch"

    def __init__(self, push: HumanPush, robot: Robot):
        self.push, self.force, self.path_ratio = push, np.nan, np.nan
        self._zero, self._limit = np.zeros(robot.nv), robot.torque_limit

    def __call__(self, t: float, state) -> np.ndarray:
        if np.isnan(self.force):
            f = self.push.last_force
            if f.any():
                ratio = _holding_ratio(state.frame(self.push.frame).J[:3].T @ f, state.g, self._limit)
                self.path_ratio = ratio if np.isnan(self.path_ratio) else max(self.path_ratio, ratio)
            if state.pairs.clearance.min() <= 0.0:
                self.force = float(np.linalg.norm(f))
        return self._zero


def _simulate(robot: Robot, push: Push, mode: str, duration: float,
              make_controller: Callable[[Robot, str], Controller], record, sim: dict) -> tuple[Log, _ContactWatch]:
    """The run of one push (see :func:`run_push`) and its contact watch."""
    choice("mode", mode, MODES)
    duration = positive("duration", duration)
    hp = HumanPush(push.frame, push.target, stiffness=2000.0, max_force=push.force, start=0.1,
                   duration=max(duration - 0.3, 0.2), damping=20.0, ramp=0.2)
    watch = _ContactWatch(hp, robot)
    ctrl = make_controller(robot, mode)
    return Simulator(robot, ctrl, **sim).run(duration, disturbance=[hp, watch], record=record), watch


def run_push(robot: Robot, push: Push, mode: str = "sum", duration: float = 1.5,
             make_controller: Callable[[Robot, str], Controller] = arm_stack, **sim) -> Outcome:
    """Simulate one push (ramp 0.2 s from t = 0.1 s, held to duration - 0.2 s) under
    ``make_controller(robot, mode)`` (default: :func:`wbc.sim.scenarios.arm_stack`, the robot's own
    d_start: the paper's 0.30 m on a robot as small as iCub put every pair of its arms within reach
    of the repulsion at rest, and its qp mode diverged); ``sim``:
    further :class:`wbc.Simulator` arguments (faults, ...)."""
    log, watch = _simulate(robot, push, mode, duration, make_controller, (), sim)
    pk = log.peaks
    return Outcome(push, mode, log.min_clearance, log.min_clearance <= 0.0, watch.force, float(pk.speed.max()),
                   float(pk.command.max()), float(pk.beyond.max()), pk.fallbacks, robot.name,
                   math.nan if log.d_start is None else float(log.d_start), float(duration), watch.path_ratio)


def push_log(robot: Robot, push: Push, mode: str = "sum", duration: float = 1.5,
             make_controller: Callable[[Robot, str], Controller] = arm_stack, record: Sequence[str] | None = None,
             **sim) -> Log:
    """The :class:`wbc.Log` of the run :func:`run_push` makes of a push (to replay it, e.g. with
    :func:`wbc.viz.replay_html`); record: the fields to keep (:meth:`wbc.Simulator.run`), None for all."""
    return _simulate(robot, push, mode, duration, make_controller, record, sim)[0]


def summary(outcomes: list[Outcome]) -> dict:
    """Runs, contacts, worst clearance (m) and its seed, the smallest force at first contact (N),
    peak speed and torque ratios, the deepest excursion past a limit, and how many runs fell in
    each group (:data:`GROUPS`), over the outcomes."""
    if not outcomes:
        raise ValueError("outcomes must not be empty")
    worst = min(outcomes, key=lambda o: o.min_clearance)
    forces = [o.contact_force for o in outcomes if o.contact]
    return {"runs": len(outcomes), "contacts": sum(o.contact for o in outcomes),
            "worst_clearance": worst.min_clearance, "worst_seed": worst.push.seed,
            "first_contact_force": min(forces) if forces else None,
            "speed": max(o.speed for o in outcomes), "torque": max(o.torque for o in outcomes),
            "beyond": max(o.beyond for o in outcomes), "fallback_ticks": sum(o.fallbacks for o in outcomes),
            **{group: sum(o.group == group for o in outcomes) for group in GROUPS}}


def summaries(outcomes: Sequence[Outcome]) -> dict[tuple[str, str, str], dict]:
    """:func:`summary` of each (robot, mode, group) apart (:attr:`Outcome.group`: a group of
    :data:`GROUPS` or "unrated"), in the order they first appear."""
    groups: dict[tuple[str, str, str], list[Outcome]] = {}
    for o in outcomes:
        groups.setdefault((o.robot, o.mode, o.group), []).append(o)
    return {k: summary(v) for k, v in groups.items()}


# -- campaigns at scale ----------------------------------------------------------------------------

RobotSpec = str | os.PathLike  #: a shipped robot's name (``wbc.robots.available()``) or a robot.toml path


def robot_spec(robot: RobotSpec) -> str:
    """The name of a shipped robot as given, or a robot.toml path made absolute: what a worker
    process loads the robot from. Raises ValueError for anything else."""
    if isinstance(robot, str) and robot in wbc.robots.available():
        return robot
    if isinstance(robot, str | os.PathLike) and str(robot) and Path(robot).is_file():
        return str(Path(robot).resolve())
    if isinstance(robot, Robot):
        raise ValueError(f"robot must be a shipped robot's name or a robot.toml path (workers load it), got the "
                         f"Robot {robot.name!r}: pass its name or spec path")
    raise ValueError(f"robot {robot!r} is neither a shipped robot ({', '.join(wbc.robots.available())}) nor a "
                     "robot.toml file")


@functools.lru_cache(maxsize=8)
def load_robot(spec: str) -> Robot:
    """The robot of a :func:`robot_spec`, loaded once per process (each worker keeps its own)."""
    return wbc.robots.load(spec) if spec in wbc.robots.available() else wbc.robots.load_spec(spec)


def _run_one(spec: str, push: Push, mode: str, duration: float, make_controller, sim: dict) -> Outcome:
    """One run of a campaign, in whichever process: the robot loaded (and kept) from its spec."""
    out = run_push(load_robot(spec), push, mode, duration, make_controller, **sim)
    return dataclasses.replace(out, robot=spec)


def _canonical(value):
    """A JSON-ready form of a campaign setting that is the same in every session; ValueError for a
    value whose repr holds a memory address (pass run_campaign's key= then)."""
    if value is None or isinstance(value, bool | int | str):
        return value
    if isinstance(value, float | np.floating):
        return _out(value)
    if isinstance(value, np.ndarray):
        return [_canonical(x) for x in value.tolist()]
    if isinstance(value, list | tuple):
        return [_canonical(x) for x in value]
    if isinstance(value, dict):
        return {str(k): _canonical(v) for k, v in sorted(value.items(), key=lambda kv: str(kv[0]))}
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {type(value).__qualname__: {f.name: _canonical(getattr(value, f.name))
                                           for f in dataclasses.fields(value)}}
    if isinstance(value, functools.partial):
        return {"partial": [_canonical(value.func), _canonical(value.args), _canonical(value.keywords)]}
    if callable(value) and hasattr(value, "__qualname__"):
        return f"{value.__module__}.{value.__qualname__}"
    text = repr(value)
    if " at 0x" in text:
        raise ValueError(f"campaign setting {text} has no stable description: pass key= to name the campaign")
    return text


#: the version of an outcome's record: 2 added path_ratio (lines of version 1 are not resumed)
RECORD_VERSION = 2


def campaign_key(robot: RobotSpec, duration: float, make_controller=arm_stack, **sim) -> str:
    """The key (16 hex digits) a campaign's JSONL lines carry: a hash of the robot spec, the
    duration (s), the controller factory, the Simulator arguments and :data:`RECORD_VERSION`, so
    that lines of another campaign in the same file are never taken for this one's."""
    settings = {"robot": robot_spec(robot), "duration": float(duration), "record": RECORD_VERSION,
                "controller": _canonical(make_controller), "sim": _canonical(sim)}
    return hashlib.sha256(json.dumps(settings, sort_keys=True).encode()).hexdigest()[:16]


def _identity(push: Push, mode: str) -> tuple:
    """What makes a run the same run: the push as drawn (its ratio left out) and the mode."""
    return push.kind, push.frame, tuple(push.target), push.force, push.seed, mode


def read_outcomes(path: str | os.PathLike, key: str | None = None) -> list[Outcome]:
    """The outcomes of a campaign JSONL file, in file order; only the lines of campaign ``key``
    if given. A last line cut short (a campaign killed while writing) is skipped; any other
    line that is not a record raises ValueError naming the file and line."""
    return [o for _, o in _read(Path(path), key)]


def _read(path: Path, key: str | None) -> list[tuple[dict, Outcome]]:
    if not path.exists():
        return []
    lines = path.read_text().split("\n")
    out = []
    for k, line in enumerate(lines):
        if not line.strip():
            continue
        try:
            record = json.loads(line)
            outcome = Outcome.from_dict(record)
        except ValueError as exc:
            if k == len(lines) - 1:  # the last line, without its newline: cut short
                continue
            raise ValueError(f"{path}, line {k + 1}: not a campaign record ({exc})") from None
        if key is None or record.get("campaign") == key:
            out.append((record, outcome))
    return out


def _drop_cut_line(path: Path) -> None:
    """Truncate a JSONL file after its last complete line: a line without its newline is a record
    cut short (the campaign was killed while writing it), and the run is made again."""
    if not path.exists():
        return
    data = path.read_bytes()
    if data and not data.endswith(b"\n"):
        with path.open("r+b") as f:
            f.truncate(data.rfind(b"\n") + 1)


def robot_label(spec: str) -> str:
    """How a robot spec is shown: a shipped robot's name, a robot.toml's folder name, or another
    spec file's stem (``icub04.toml`` -> ``icub04``)."""
    if os.sep not in spec and "/" not in spec:
        return spec
    path = Path(spec)
    return path.parent.name if path.stem == "robot" else path.stem


def _executor(runs: list[tuple[Push, str]], spec: str, duration: float, make_controller, sim: dict,
              scheduler, workers: int | None) -> Iterator[tuple[int, Outcome]]:
    """(index into runs, outcome) of each run as it finishes, on the executor asked for."""
    args = (duration, make_controller, sim)
    if not runs:
        return
    if scheduler is None and (workers == 1 or len(runs) == 1):
        for i, (push, mode) in enumerate(runs):
            try:
                outcome = _run_one(spec, push, mode, *args)
            except Exception as exc:
                _note(exc, runs[i])
                raise
            yield i, outcome
        return
    if scheduler is None:
        n = min(workers or os.cpu_count() or 1, len(runs))
        pool = ProcessPoolExecutor(n, mp_context=multiprocessing.get_context("spawn"))
        try:
            with _single_threaded_blas():  # the workers start (on the first submits) with these
                futures = {pool.submit(_run_one, spec, push, mode, *args): i for i, (push, mode) in enumerate(runs)}
            for f in as_completed(futures):
                yield futures[f], _result(f, runs[futures[f]])
        finally:
            pool.shutdown(wait=True, cancel_futures=True)
        return
    yield from _dask(runs, spec, args, scheduler, workers)


#: what Dask's nanny sets for its workers (distributed.nanny.pre-spawn-environ), set for the local ones
#: too: a worker per core with a BLAS thread pool each oversubscribes the cores (measured on 2 cores:
#: 16 runs took 7.4 s with the pools, 3.3 s without)
SINGLE_THREADED = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


@contextlib.contextmanager
def _single_threaded_blas() -> Iterator[None]:
    """os.environ with :data:`SINGLE_THREADED` (where not set already) inside the block, for the
    processes started in it; restored after."""
    added = {k: v for k, v in SINGLE_THREADED.items() if k not in os.environ}
    os.environ.update(added)
    try:
        yield
    finally:
        for k in added:
            os.environ.pop(k, None)


def _dask(runs, spec, args, scheduler, workers) -> Iterator[tuple[int, Outcome]]:
    """The runs on a Dask cluster: scheduler an address ("tcp://..."), a distributed.Client, or
    "local" for a LocalCluster of ``workers`` single-threaded worker processes, closed after."""
    try:
        import distributed
    except ImportError:
        raise ValueError("scheduler= needs dask.distributed: pip install 'wbc[campaign]'") from None
    with contextlib.ExitStack() as stack:
        if isinstance(scheduler, distributed.Client):
            client = scheduler
        elif scheduler == "local":
            n = min(workers or os.cpu_count() or 1, len(runs))
            cluster = stack.enter_context(distributed.LocalCluster(
                n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None))
            client = stack.enter_context(distributed.Client(cluster))
        else:
            client = stack.enter_context(distributed.Client(scheduler))
        futures = {client.submit(_run_one, spec, push, mode, *args, pure=False): i
                   for i, (push, mode) in enumerate(runs)}
        try:
            for f in distributed.as_completed(futures):
                yield futures[f], _result(f, runs[futures[f]])
        finally:
            client.cancel([f for f in futures if not f.done()])


def _result(future, run: tuple[Push, str]) -> Outcome:
    """A finished run's outcome; its exception noted with the run (seed, mode) it came from."""
    try:
        return future.result()
    except Exception as exc:
        _note(exc, run)
        raise


def _note(exc: Exception, run: tuple[Push, str]) -> None:
    exc.add_note(f"in the campaign run of seed {run[0].seed}, mode {run[1]!r}")


def _check_scheduler(scheduler) -> None:
    """Refuse, before any run, a scheduler that is none of those run_campaign takes."""
    if scheduler is None or scheduler == "local" or isinstance(scheduler, str) and "://" in scheduler:
        return
    if not isinstance(scheduler, str):
        try:
            import distributed
        except ImportError:
            distributed = None
        if distributed is not None and isinstance(scheduler, distributed.Client):
            return
    raise ValueError(f"scheduler must be None (local processes), 'local' (a Dask LocalCluster), a scheduler "
                     f"address such as 'tcp://host:8786' or a distributed.Client, got {scheduler!r}")


def run_campaign(robot: RobotSpec, pushes: int | Sequence[Push], modes: Sequence[str] = MODES,
                 duration: float = 1.5, *, seed: int = 0, forces: tuple[float, float] = (40.0, 200.0),
                 within: float | None = None, jsonl: str | os.PathLike | None = None, scheduler=None,
                 workers: int | None = None,
                 progress: bool = True, make_controller: Callable[[Robot, str], Controller] = arm_stack,
                 key: str | None = None, **sim) -> list[Outcome]:
    """Every push under every mode (``len(pushes) * len(modes)`` runs of :func:`run_push`), in
    parallel; the outcomes in the order push by push, mode by mode, each with ``robot`` the spec.

    robot: a shipped robot's name or a robot.toml path; each worker loads it once (robots are not
    shipped to workers). pushes: the pushes, or a number n of them to draw
    (:func:`draw_pushes` with ``seed``, ``forces`` N and ``within``: None, or forces capped at
    that share of what the drives resist), each rated (:func:`resist_ratio`).
    duration: simulated time of each run (s). sim: further :class:`wbc.Simulator` arguments.

    Where the runs go: ``scheduler=None`` local processes ("spawn"), ``workers`` of them (default:
    the CPU count; 1 runs them in this process, one after the other); ``scheduler="local"`` a Dask
    ``LocalCluster`` of ``workers`` processes, closed after; an address ("tcp://host:8786") or a
    ``distributed.Client``: that Dask cluster (``workers`` is then its own). Dask is the optional
    extra ``campaign``. Local workers, like Dask's, run single-threaded BLAS (:data:`SINGLE_THREADED`).
    The outcomes are the same whichever way the runs go.

    jsonl: a file each outcome is appended to (and flushed) as it finishes, one line of named
    fields (:meth:`Outcome.to_dict`) plus ``"campaign"``, the campaign's key
    (:func:`campaign_key`, or ``key`` if given). Runs whose line is already there for the same
    key are not run again: an interrupted campaign, started again, resumes (a last line cut short
    by a kill is dropped and its run made again). progress: a tqdm bar of the runs (on stderr).
    A run that raises stops the campaign (the error notes its seed and mode); the outcomes
    written so far stay in the file."""
    spec = robot_spec(robot)
    _check_scheduler(scheduler)
    modes = tuple(choice("modes", m, MODES) for m in modes)
    if not modes:
        raise ValueError(f"modes must name at least one of {MODES}")
    duration = positive("duration", duration)
    integer("seed", seed, 0)
    if workers is not None:
        integer("workers", workers, 1)
    base = load_robot(spec)
    if isinstance(pushes, int | np.integer) and not isinstance(pushes, bool):
        pushes = draw_pushes(base, integer("pushes", pushes, 1), seed=seed, forces=forces, within=within)
    else:
        pushes = [p if not math.isnan(p.resist_ratio) else dataclasses.replace(p, resist_ratio=resist_ratio(base, p))
                  for p in _pushes(pushes)]
    key = campaign_key(spec, duration, make_controller, **sim) if key is None else key
    runs = [(p, m) for p in pushes for m in modes]
    done: dict[tuple, Outcome] = {}
    path = None if jsonl is None else output_file("jsonl", jsonl)
    if path is not None:
        _drop_cut_line(path)
        for _, o in _read(path, key):
            done.setdefault(_identity(o.push, o.mode), o)
    todo = [r for r in runs if _identity(*r) not in done]
    results = dict(done)
    with contextlib.ExitStack() as stack:
        out = None if path is None else stack.enter_context(path.open("a"))
        bar = stack.enter_context(tqdm(total=len(runs), initial=len(runs) - len(todo), disable=not progress,
                                       unit="run", desc=f"campaign {robot_label(spec)}"))
        for i, outcome in _executor(todo, spec, duration, make_controller, sim, scheduler, workers):
            results[_identity(*todo[i])] = outcome
            if out is not None:
                out.write(json.dumps({"campaign": key, **outcome.to_dict()}, allow_nan=False) + "\n")
                out.flush()
            bar.update(1)
    return [results[_identity(*r)] for r in runs]


def _pushes(pushes) -> list[Push]:
    try:
        pushes = list(pushes)
    except TypeError:
        raise ValueError(f"pushes must be a number of pushes to draw or a sequence of Push, got {pushes!r}") from None
    if not pushes or not all(isinstance(p, Push) for p in pushes):
        raise ValueError(f"pushes must be a number of pushes to draw or a non-empty sequence of Push, got {pushes!r}")
    return pushes
