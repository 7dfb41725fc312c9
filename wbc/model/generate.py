"""A skeleton spec from a URDF: capsules fitted to the links' shapes, pairs by sampling, a neutral
posture; written as an editable robot.toml with a report (``wbc skeleton URDF``).

The steps (docs/bring_your_robot.md):

1. the model: pinocchio's, with the locked joints removed (:mod:`wbc.model.urdf`), the effort and
   speed limits given replacing the URDF's, and every limit checked as a spec checks it
   (:func:`wbc.model.spec.limit_violations`: a URDF's placeholder limits are an error listing the
   joints, before anything is fitted or written);
2. the capsules: one per body, fitted to its links' collision shapes (visual ones where a link has
   none), tiny bodies merged into their parent, bulky ones split (:func:`wbc.model.fit.fit_capsules`);
3. the pairs: every pair that is not adjacent, never within d_start over the random samples,
   nearly always in contact, or in contact at neutral (:mod:`wbc.model.matrix`); with ``limited``
   (``--limited``), nor one at most two joints apart that the joints' limits keep clear in every sample;
4. the neutral posture: from the joints' midpoints or requested TCP positions, inside the limits
   and clear of the remaining pairs (:func:`wbc.model.neutral.find_neutral`).

On a free base with legs (:func:`leg_chains`), the robot stands (:mod:`wbc.model.standing`): the
spec gets ``unactuated = ["root_joint"]``, a sole per foot, and a neutral posture whose legs and
base are the standing posture (feet flat, soles on z = 0); the neutral's search then moves only the
other joints (arms, torso, head), the trunk (the joints in no arm) from upright (0) rather than from
its midpoints, and pairs only the legs and the base move relative to each other are left out of it
(the "neutral" rule excludes those in contact there).
"""

from __future__ import annotations

import fnmatch
import os
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
import pinocchio as pin

from wbc.checks import check_model, integer, positive, scalar, string
from wbc.model.export import Exported, link_bodies, read_srdf, segment_links, write
from wbc.model.fit import CapsuleFit, fit_capsules, shape_points
from wbc.model.matrix import (
    REASONS,
    Exclusion,
    PairSamples,
    collision_matrix,
    endpoints,
    pair_clearance,
    sample_pairs,
)
from wbc.model.neutral import Neutral, check_targets, find_neutral
from wbc.model.robot import Robot, arm_specs, check_robot
from wbc.model.skeleton import Segment
from wbc.model.spec import (
    DIGITS,
    LIMIT_TABLES,
    limit_values,
    limit_violations,
    set_limits,
    toml_key,
    toml_number,
    toml_str,
)
from wbc.model.standing import CROUCH, MAX_CROUCH, SOLE_BAND, Balance, Standing, balance, feet, stand
from wbc.model.urdf import UrdfSource, build, default_package_dirs, geometry, locked_joints, package_share, source_of

MIN_ARM_JOINTS = 3  #: a leaf chain of at least this many joints is taken for an arm
LEG_WORDS = ("foot", "ankle", "sole", "toe", "contact")  #: a chain with a joint or TCP so named is a leg
HEAD_WORDS = ("head", "neck", "gaze")  #: and one so named (not a leg) is a head
MAX_CAPSULE = 10.0  #: m: the largest radius or length of a fitted capsule
LOWEST = 0.01  #: m: a chain reaching this close to the model's lowest frame at q = 0 is a leg (with another)


@dataclass
class GeneratedSkeleton:
    """What :func:`skeleton_from_urdf` produced.

    Attributes:
        robot: the robot loaded with the generated skeleton, arms and neutral posture.
        source: the model's source (URDF, package folders, locks, base).
        fits: one :class:`wbc.model.fit.CapsuleFit` per segment.
        pairs: the pairs kept (segment names).
        exclusions: the pairs left out, with reasons.
        neutral: the neutral posture found.
        arms: {arm: {"joints": [...], "tcp": frame}}.
        unbounded: continuous joints left in the model.
        d_start: the avoidance distance (m) the pairs were chosen for.
        samples: the number of random configurations drawn.
        effort: {joint: limit (N m or N)} replacing the URDF's, the spec's ``[effort]`` table.
        speed: {joint: limit (rad/s or m/s)} replacing the URDF's, the spec's ``[speed]`` table.
        srdf: the SRDF whose disabled pairs it started from, or None.
        standing: the standing posture and soles of a robot on a free base with legs, else None.
        balance: its centre of mass against the soles' support polygon at the neutral posture, or None.
        limited: whether the "limited" rule excluded pairs (:mod:`wbc.model.matrix`).
    """

    robot: Robot
    source: UrdfSource
    fits: list[CapsuleFit]
    pairs: list[tuple[str, str]]
    exclusions: list[Exclusion]
    neutral: Neutral
    arms: dict[str, dict]
    unbounded: list[str]
    d_start: float
    samples: int
    effort: dict[str, float] = field(default_factory=dict)
    speed: dict[str, float] = field(default_factory=dict)
    srdf: Path | None = None
    standing: Standing | None = None
    balance: Balance | None = None
    limited: bool = False

    def toml(self, spec_path: str | Path | None = None, name: str | None = None, command: str | None = None) -> str:
        """The spec as robot.toml text; the URDF is written as an installed package's file when it is
        one, else relative to spec_path's folder (absolute without spec_path); command, the command
        line that generated it, is named in its first comment (else `wbc skeleton`)."""
        return spec_text(self, spec_path, name, command)

    def report(self) -> str:
        """Per capsule: links, points, enclosure and volume ratio; then the pair counts by reason."""
        return report_text(self)

    def export(self, urdf: str | Path | None = None, srdf: str | Path | None = None,
               placo: str | Path | None = None, capsule: str = "cylinder") -> Exported | None:
        """Write the skeleton for other tools (:func:`wbc.model.export.write`): the URDF with the
        capsules, MoveIt's SRDF with this generation's reasons, placo's collision pairs; an SRDF
        written without the URDF keeps the pairs the SRDF it started from disabled."""
        return write(self.robot, self.exclusions, urdf=urdf, srdf=srdf, placo=placo, capsule=capsule,
                     header=f"{self.samples} random samples, d_start {self.d_start:.2f} m",
                     keep=None if self.srdf is None else read_srdf(self.srdf))


def _continuous(model: pin.Model) -> list[str]:
    return [model.names[j] for j in range(1, model.njoints) if model.joints[j].nq == 2 and model.joints[j].nv == 1]


def arm_chain(model: pin.Model, frame: str) -> list[str]:
    """The 1-DoF joints from the frame's body up to (not including) the first joint with another
    moving child: the arm that carries the frame."""
    check_model(model)
    if not isinstance(frame, str) or not model.existFrame(frame):
        raise ValueError(f"frame: unknown frame {frame!r}; the model's frames are {[f.name for f in model.frames]}")
    return [model.names[j] for j in _chain_ids(model, model.frames[model.getFrameId(frame)].parentJoint)
            if model.joints[j].nv == 1]


def _chain_ids(model: pin.Model, joint: int) -> list[int]:
    """The joints from the first one below a branching (a joint with another moving child) down to joint."""
    children: dict[int, list[int]] = {}
    for j in range(1, model.njoints):
        children.setdefault(model.parents[j], []).append(j)
    chain = []
    while joint > 0:
        chain.append(joint)
        parent = model.parents[joint]
        if len(children.get(parent, [])) > 1:
            break
        joint = parent
    return chain[::-1]


@dataclass(frozen=True)
class LeafChain:
    """A chain of the kinematic tree that ends at a body without moving children.

    Attributes:
        tcp: the deepest frame on its last body.
        joints: its 1-DoF joints, from the first branching above it (:func:`arm_chain`).
        role: "arm"; "short" (fewer than MIN_ARM_JOINTS joints: a finger, a wheel); "leg" (a joint or
            the TCP named like LEG_WORDS, or, with another such chain, a frame of it at the lowest
            height of the model's frames at q = 0, within LOWEST); "head" (named like HEAD_WORDS).
        wrist: for a short chain, the deepest frame of the body it hangs from when that body ends a
            chain of MIN_ARM_JOINTS or more joints (a gripper's arm: a candidate TCP), else None.
    """

    tcp: str
    joints: tuple[str, ...]
    role: str
    wrist: str | None = None


def named_like(names, words) -> bool:
    """Whether any of the names contains any of the words (case-insensitive)."""
    return any(w in n.lower() for n in names for w in words)


def leaf_chains(model: pin.Model) -> list[LeafChain]:
    """The tree's leaf chains in model joint order, each with its role (:class:`LeafChain`)."""
    check_model(model)
    data = model.createData()
    pin.framesForwardKinematics(model, data, pin.neutral(model))
    height = np.array([data.oMf[i].translation[2] for i in range(model.nframes)])
    has_child = {model.parents[j] for j in range(1, model.njoints)}
    leaves = [j for j in range(1, model.njoints) if j not in has_child]
    chains = {leaf: _chain_ids(model, leaf) for leaf in leaves}
    lowest = {leaf: min(height[i] for i, f in enumerate(model.frames) if f.parentJoint in chain)
              for leaf, chain in chains.items()}
    at_floor = [leaf for leaf in leaves if lowest[leaf] <= height.min() + LOWEST]
    out = []
    for leaf in leaves:
        tcp = [f.name for f in model.frames if f.parentJoint == leaf][-1]
        joints = tuple(model.names[j] for j in chains[leaf] if model.joints[j].nv == 1)
        names = (tcp, *joints)
        wrist = None
        if len(joints) < MIN_ARM_JOINTS:
            role = "short"
            parent = model.parents[chains[leaf][0]]
            above = [f.name for f in model.frames if f.parentJoint == parent] if parent > 0 else []
            if above and len(arm_chain(model, above[-1])) >= MIN_ARM_JOINTS:
                wrist = above[-1]
        elif named_like(names, LEG_WORDS) or (len(at_floor) > 1 and leaf in at_floor):
            role = "leg"
        elif named_like(names, HEAD_WORDS):
            role = "head"
        else:
            role = "arm"
        out.append(LeafChain(tcp, joints, role, wrist))
    return out


def side_of(name: str) -> str | None:
    """"left" or "right" when a frame's name says so ("left", or "l" between underscores), else None."""
    return next((s for s in ("left", "right") if re.search(rf"(^|_){s[0]}(_|$)|{s}", name.lower())), None)


def leg_chains(model: pin.Model) -> list[LeafChain]:
    """The leaf chains a robot on a free base stands on: the "leg" ones (:func:`leaf_chains`), and the
    chains too short for an arm whose joints or TCP are named like a leg's (LEG_WORDS: Solo8's legs
    of two joints)."""
    return [c for c in leaf_chains(model) if c.role == "leg" or named_like((c.tcp, *c.joints), LEG_WORDS)]


def detect_arms(model: pin.Model) -> dict[str, dict]:
    """Arms guessed from the tree: the leaf chains whose role is "arm" (:func:`leaf_chains`: at least
    MIN_ARM_JOINTS 1-DoF joints, neither a leg nor a head), their TCP the deepest frame on their last
    body; named "left"/"right" when the TCP's name says so (:func:`side_of`), else arm0, arm1, ..."""
    arms: dict[str, dict] = {}
    for chain in leaf_chains(model):
        if chain.role != "arm":
            continue
        tcp = chain.tcp
        side = side_of(tcp)
        name = side if side and side not in arms else f"arm{len(arms)}"
        arms[name] = {"joints": list(chain.joints), "tcp": tcp}
    return arms


def no_arms_message(model: pin.Model) -> str:
    """Why no arm was found, with the tree's leaf chains and how to name the arms."""
    chains = leaf_chains(model)
    long = [f"{c.tcp!r} ({len(c.joints)} joints, a {c.role})" for c in chains if c.role != "short"]
    short = [c.tcp for c in chains if c.role == "short"]
    wrists = list(dict.fromkeys(c.wrist for c in chains if c.wrist))
    rows = long + ([f"{len(short)} chains of fewer than {MIN_ARM_JOINTS} joints (fingers, wheels, ...: "
                    f"{', '.join(map(repr, short[:4]))}{', ...' if len(short) > 4 else ''})"] if short else [])
    hint = f"; candidate TCPs at the bodies the short chains hang from: {wrists}" if wrists else ""
    example = (wrists or [c.tcp for c in chains] or ["TCP_FRAME"])[0]
    return (f"no arm found among the tree's leaf chains: {', '.join(rows) or 'none'}{hint}. Name each arm by "
            f"its TCP frame: --arm NAME=TCP (e.g. --arm left={example}; in Python arms={{'left': {{'joints': "
            f"arm_chain(model, {example!r}), 'tcp': {example!r}}}}}), or lock the grippers' and fingers' joints "
            "(--lock 'gripper_*=0') so that the arms end at leaves; arms={} builds a skeleton without arms")


def _segments(fits: Sequence[CapsuleFit]) -> list[Segment]:
    return [Segment(f.name, f.frame, tuple(float(x) for x in f.capsule.a), tuple(float(x) for x in f.capsule.b),
                    float(f.capsule.radius), allow_point=_point(f.capsule))
            for f in fits]


def _point(capsule) -> bool:
    """Whether a fitted capsule is a sphere, as fitted or as written (its endpoints rounded to DIGITS
    decimals may coincide: the written one is then a sphere, still enclosing, see _radius)."""
    return bool(np.allclose(capsule.a, capsule.b)) or [toml_number(x) for x in capsule.a] == [
        toml_number(x) for x in capsule.b]


def _check_sizes(fits: Sequence[CapsuleFit]) -> None:
    """Every fitted capsule's radius and length must be <= MAX_CAPSULE (m): a larger one comes from a
    mesh in other units or a wrong scale, not from a robot."""
    for f in fits:
        for what, x in (("radius", f.capsule.radius), ("length", f.capsule.length)):
            if not x <= MAX_CAPSULE:
                raise ValueError(f"segment {f.name!r} (links {list(f.links)}, {f.source} shapes): capsule {what} "
                                 f"{x:.3g} m is outside the accepted range [0, {MAX_CAPSULE:g}] m; check the links' "
                                 "mesh scales and units (a mesh in mm needs scale=\"0.001 0.001 0.001\")")


def _check_unique(model: pin.Model, frames: Sequence[str]) -> None:
    """Every frame a spec would name must be the only frame of the model with that name."""
    for name in dict.fromkeys(frames):
        kinds = [str(f.type).rsplit(".", 1)[-1] for f in model.frames if f.name == name]
        if len(kinds) > 1:
            raise ValueError(f"frame {name!r}: {len(kinds)} frames of the model have this name ({', '.join(kinds)}), "
                             "and a spec names frames; rename the URDF's joint or link so that the names differ")


def _no_pairs_message(model: pin.Model, fits: Sequence[CapsuleFit], exclusions: Sequence[Exclusion]) -> str:
    """Why the skeleton has no pair, with the bodies that got no capsule and the way to accept it."""
    fitted = {link for f in fits for link in f.links}
    bare = [model.names[j] for j in range(1, model.njoints)
            if not any(f.parentJoint == j and f.type == pin.FrameType.BODY and f.name in fitted for f in model.frames)]
    counts = ", ".join(f"{sum(e.reason == r for e in exclusions)} {r}" for r in REASONS
                       if r != "limited" or any(e.reason == r for e in exclusions))
    return (f"the skeleton has no pair to check: {len(fits)} segments {[f.name for f in fits]}, every pair excluded "
            f"({counts}), so nothing is protected" + (f"; the bodies of joints {bare} have no collision or visual "
                                                      "shape and get no capsule" if bare else "")
            + ". Give those links shapes, lower d_start or draw more samples; pass allow_no_pairs=True "
            "(--allow-no-pairs) to accept a skeleton without pairs")


LIMIT_OPTIONS = {"effort": "EFFORT", "speed": "SPEED"}  #: the placeholder of each limit in a hint


def expand_limits(model: pin.Model, key: str, patterns: Mapping[str, float] | None,
                  source: UrdfSource | None = None) -> dict[str, float]:
    """{joint: limit} from {joint name or glob pattern: limit} (``key`` "effort" or "speed"): the values
    checked as a spec's table (:func:`wbc.model.spec.limit_values`), every pattern matching at least
    one 1-DoF joint of the model; a joint several patterns match takes the last one's value. With
    the source, a pattern that matches only locked joints says so."""
    values = limit_values(key, {} if patterns is None else patterns)
    names = [model.names[j] for j in range(1, model.njoints) if model.joints[j].nv == 1]
    out: dict[str, float] = {}
    for pattern, value in values.items():
        matched = [n for n in names if fnmatch.fnmatchcase(n, pattern)]
        if not matched:
            locked = [] if source is None else [n for n in locked_joints(source) if fnmatch.fnmatchcase(n, pattern)]
            if locked:
                raise ValueError(f"{key}: {pattern!r} matches only locked joints {locked}, which have no limits "
                                 "in the model; leave it out")
            raise ValueError(f"{key}: {pattern!r} matches no 1-DoF joint of the model; they are {names}")
        out.update(dict.fromkeys(matched, value))
    return {n: out[n] for n in names if n in out}  # in model order


def _compact(group: Sequence[str], names: Sequence[str]) -> list[str]:
    """The joints of group as glob patterns ``prefix_*`` and names: for each joint the broadest
    pattern (its name's words before an underscore, fewest first) that matches two or more of
    names, all of them in group; else its name."""
    out: list[str] = []
    for n in group:
        words = n.split("_")
        item = n
        for k in range(1, len(words)):
            pattern = "_".join(words[:k]) + "_*"
            matched = [m for m in names if fnmatch.fnmatchcase(m, pattern)]
            if len(matched) > 1 and set(matched) <= set(group):
                item = pattern
                break
        if item not in out:
            out.append(item)
    return out


def limits_message(model: pin.Model, bad: Sequence[tuple[str, str, float]]) -> str:
    """Which joints have limits a spec refuses (:func:`wbc.model.spec.limit_violations`), grouped by
    limit and value, and the fix as ``--speed 'torso_*=SPEED'`` options (and in Python)."""
    names = [model.names[j] for j in range(1, model.njoints) if model.joints[j].nv == 1]
    groups: dict[tuple[str, float], list[str]] = {}
    for joint, key, x in bad:
        groups.setdefault((key, x), []).append(joint)
    rows, fixes = [], {key: [] for key in LIMIT_TABLES}
    for (key, x), joints in groups.items():
        limit, _, unit, upper = LIMIT_TABLES[key]
        items = _compact(joints, names)
        counted = [f"{i} ({sum(fnmatch.fnmatchcase(j, i) for j in joints)} joints)" if "*" in i else i for i in items]
        rows.append(f"{limit} {x:g} {unit} on {', '.join(counted)} (must be > 0, at most {upper:g})")
        fixes[key] += [i for i in items if i not in fixes[key]]
    options = " ".join(f"--{key} '{i}={LIMIT_OPTIONS[key]}'" for key, items in fixes.items() for i in items)
    python = ", ".join(f"{key}={{{items[0]!r}: {LIMIT_OPTIONS[key]}{', ...' if len(items) > 1 else ''}}}"
                       for key, items in fixes.items() if items)
    units = "; ".join(f"{LIMIT_OPTIONS[key]} in {LIMIT_TABLES[key][2]}" for key, items in fixes.items() if items)
    count = len({joint for joint, _, _ in bad})
    return (f"{count} joint{'s' if count > 1 else ''} of the model have limits a spec refuses (placeholders?): "
            f"{'; '.join(rows)}. Give their real limits: {options} ({units}; in Python {python}), or correct the "
            "URDF's <limit>")


def skeleton_from_urdf(urdf: str | Path, *, package_dirs: Sequence[str | Path] = (),
                       lock: Mapping[str, float] | None = None, base: str = "fixed",
                       arms: Mapping[str, Mapping] | None = None,
                       targets: Mapping[str, Sequence[float]] | None = None, d_start: float = 0.10,
                       samples: int = 2000, seed: int = 0, margin: float = 0.02, name: str | None = None,
                       merge_below: float = 0.03, split_above: float = 2.5,
                       allow_no_pairs: bool = False, effort: Mapping[str, float] | None = None,
                       speed: Mapping[str, float] | None = None,
                       srdf: str | Path | None = None, crouch: float = CROUCH,
                       stance: float = 0.0, limited: bool = False) -> GeneratedSkeleton:
    """Build a skeleton spec for a URDF (module docstring).

    Args:
        urdf: the URDF file.
        package_dirs: folders where its package:// URIs are resolved (its ancestor folders are tried too).
        lock: {joint or glob pattern: value} joints removed from the model (fingers, legs, wheels).
        base: "fixed", "planar" (a mobile base) or "free".
        arms: {arm: {"joints": [...], "tcp": frame}}; None guesses them (:func:`detect_arms`: legs and
            heads are not arms), and finding none is an error that lists the tree's leaf chains; {} is
            a skeleton without arms.
        targets: {TCP frame: world position (m)} for the neutral posture; None: the joints' midpoints.
        d_start: the avoidance distance (m): pairs never closer than it are excluded.
        samples: random configurations for the collision matrix.
        seed: their random seed.
        margin: the clearance (m) the neutral posture keeps between the pairs it can move apart.
        name: the robot's name (default: the URDF file's stem).
        merge_below, split_above: see :func:`wbc.model.fit.fit_capsules`.
        allow_no_pairs: accept a skeleton whose pairs are all excluded (it protects nothing); else
            that is an error naming the bodies without shapes.
        effort: {joint or glob pattern: limit (N m or N), > 0, at most MAX_EFFORT} replacing the
            URDF's effort limits; written as the spec's ``[effort]`` table, one entry per joint.
        speed: {joint or glob pattern: limit (rad/s or m/s), > 0, at most MAX_SPEED} replacing the
            URDF's velocity limits; written as the spec's ``[speed]`` table.
        srdf: an SRDF (MoveIt's) to start from: a pair of segments all of whose links' pairs it
            disables (:func:`wbc.model.export.segment_links`) is excluded with reason "srdf" and
            the SRDF's reason; the sampling's rules then exclude more, never fewer.
        crouch: on a free base with legs, the fraction of the leg length the hips are lowered by
            when standing (:func:`wbc.model.standing.stand`).
        stance: on a free base with legs, how far (m) each foot is moved outwards along the world y
            axis from its zero posture's y when standing, to stand the legs apart (at most
            wbc.model.standing.MAX_STANCE of the leg length; :func:`wbc.model.standing.stand`).
        limited: also exclude the pairs at most LIMITED_JOINTS joints apart that are never closer
            than LIMITED_MARGIN in the samples and at the neutral posture, with reason "limited"
            (:mod:`wbc.model.matrix`): the joints' limits keep them apart, and kept they would only
            push as springs at rest. Off by default. The neutral posture is searched as without it
            (the rule only leaves pairs out of the skeleton).

    Raises:
        ValueError: for a bad argument, a URDF or mesh that cannot be read (naming the file and the
            link), a joint's effort or velocity limit (after effort and speed) that a spec refuses
            (:func:`limits_message`: the joints and the --effort/--speed options to give), a capsule
            larger than MAX_CAPSULE, no arm found, or no pair left; on a free base with legs, a
            foot without a level frame or shapes, a standing posture not found, or a centre of
            mass outside the soles' support polygon at the neutral posture.
    """
    d_start = positive("d_start", d_start)
    samples = integer("samples", samples, minimum=1)
    seed = integer("seed", seed)
    margin = scalar("margin", margin)
    crouch = scalar("crouch", crouch)
    if not 0.0 <= crouch <= MAX_CROUCH:
        raise ValueError(f"crouch must be a fraction of the leg length in [0, {MAX_CROUCH}], got {crouch!r}")
    stance = scalar("stance", stance)  # its upper bound, a fraction of the leg length, is stand()'s
    arms = None if arms is None else arm_specs(arms)
    check_targets(targets)
    if name is not None:
        string("name", name)
    if not isinstance(allow_no_pairs, bool):
        raise ValueError(f"allow_no_pairs must be True or False, got {allow_no_pairs!r}")
    if not isinstance(limited, bool):
        raise ValueError(f"limited must be True or False, got {limited!r}")
    source = source_of(urdf, package_dirs, lock, base)
    name = source.path.stem if name is None else name
    model, mimic, offset = build(source)
    if srdf is not None:  # before the sampling: a wrong file is refused at once
        read_srdf(srdf, model)
    limits = {"effort": expand_limits(model, "effort", effort, source),
              "speed": expand_limits(model, "speed", speed, source)}
    set_limits(model, limits)
    bad = limit_violations(model)
    if bad:
        raise ValueError(f"urdf {str(source.path)!r}: {limits_message(model, bad)}")
    collision = geometry(model, source.path, "collision", source.package_dirs)
    visual = geometry(model, source.path, "visual", source.package_dirs)
    fits = fit_capsules(model, collision, visual, merge_below=merge_below, split_above=split_above)
    if not fits:
        raise ValueError(f"urdf {str(source.path)!r}: no link has a collision or visual shape to fit capsules to")
    _check_sizes(fits)
    segments = _segments(fits)
    if arms is None:
        arms = detect_arms(model)
        if not arms:
            raise ValueError(f"urdf {str(source.path)!r}: {no_arms_message(model)}")
    legs = leg_chains(model) if source.base == "free" else []
    standing = None
    if legs:
        sides = [side_of(c.tcp) for c in legs]
        names = sides if None not in sides and len(set(sides)) == len(sides) else [c.tcp for c in legs]
        standing = stand(model, feet(model, dict(zip(names, legs, strict=True)), collision, visual), crouch,
                         stance)
    _check_unique(model, [f.frame for f in fits] + [a["tcp"] for a in arms.values()]
                  + ([f.sole.frame for f in standing.feet.values()] if standing else []))
    unbounded = _continuous(model)
    bare = Robot(model, segments, pairs=[], coupling=mimic, coupling_offset=offset, arms=arms, name=name,
                 source=source)
    sampled = sample_pairs(bare, segments, samples, seed)
    imported = {} if srdf is None else srdf_exclusions(bare, sampled, srdf)
    candidates, _ = collision_matrix(sampled, np.ones(len(sampled.names)), d_start)
    candidates = [p for p in candidates if frozenset(p) not in imported]
    hold = prefer = None
    if standing is not None:
        hold = standing.values
        candidates = _movable(bare, segments, candidates, hold)
        prefer = _upright(bare, arms, hold)
    neutral = find_neutral(bare, segments, candidates, targets=targets, margin=margin, hold=hold, prefer=prefer)
    at_neutral = pair_clearance(bare, segments, sampled.names, neutral.q)
    pairs, exclusions = collision_matrix(sampled, at_neutral, d_start, limited=limited)
    if imported:
        for p in pairs:  # the SRDF overrides the samples
            key = frozenset(p)
            if key in imported:
                e = imported[key]
                imported[key] = replace(e, srdf_reason=f"{e.srdf_reason}; the sampled rules keep it")
        pairs = [p for p in pairs if frozenset(p) not in imported]
        exclusions = [e for e in exclusions if frozenset((e.a, e.b)) not in imported] + list(imported.values())
    if not pairs and not allow_no_pairs:
        raise ValueError(f"urdf {str(source.path)!r}: {_no_pairs_message(model, fits, exclusions)}")
    excluded = [(e.a, e.b) for e in exclusions if e.reason != "adjacent"]
    robot = Robot(model, segments, exclude=excluded, coupling=mimic, coupling_offset=offset, arms=arms,
                  neutral=neutral.values, name=name, source=source, d_start=d_start,
                  unactuated=[model.names[1]] if standing else (), soles=standing.soles() if standing else None)
    balanced = None
    if standing is not None:
        balanced = balance(model, robot.full(robot.neutral()), robot.soles.values())
        if not balanced.inside:
            raise ValueError(f"urdf {str(source.path)!r}: at the neutral posture the centre of mass (x, y) "
                             f"{np.round(balanced.com[:2], 4).tolist()} m is {-balanced.margin * 1000:.1f} mm outside "
                             f"the soles' support polygon {np.round(balanced.polygon, 4).tolist()}: the robot would "
                             "fall; move the arms with targets (--target) or change the crouch or the stance")
    return GeneratedSkeleton(robot, source, list(fits), pairs, exclusions, neutral, arms, unbounded, d_start, samples,
                             limits["effort"], limits["speed"], None if srdf is None else Path(srdf).resolve(),
                             standing, balanced, limited)


def _upright(robot: Robot, arms: Mapping[str, Mapping], hold: Mapping[str, object]) -> dict[str, float]:
    """{joint: 0.0} for a standing robot's trunk (torso, waist, head: the 1-DoF joints in no arm, not
    held) where 0 is within the limits: it starts upright rather than at its joints' midpoints."""
    in_arms = {j for a in arms.values() for j in a["joints"]}
    out = {}
    for j in robot.joint_names:
        if j in in_arms or j in hold or not robot.limited[robot.joint_index(j)]:
            continue
        k = robot.q_index_of_v[robot.joint_index(j)]
        if robot.lower[k] <= 0.0 <= robot.upper[k]:
            out[j] = 0.0
    return out


def _movable(robot: Robot, segments: Sequence[Segment], pairs: Sequence[tuple[str, str]],
             hold: Mapping[str, object]) -> list[tuple[str, str]]:
    """The pairs that a joint outside hold moves relative to each other (the others only the held
    joints move: the neutral's search cannot change them)."""
    model = robot.model
    free = np.ones(model.nv, dtype=bool)
    for j in hold:
        jm = model.joints[model.getJointId(j)]
        free[jm.idx_v:jm.idx_v + jm.nv] = False
    joint = {s.name: model.frames[model.getFrameId(s.frame)].parentJoint for s in segments}
    return [(a, b) for a, b in pairs if ((robot.support[joint[a]] ^ robot.support[joint[b]]) & free).any()]


def srdf_exclusions(robot: Robot, sampled: PairSamples, srdf: str | Path) -> dict[frozenset[str], Exclusion]:
    """{pair of segment names: its "srdf" Exclusion} for every sampled pair whose links' pairs
    (:func:`wbc.model.export.segment_links`, links of different bodies) the SRDF all disables;
    the evidence is the samples'. An SRDF naming links the model does not have is an error."""
    disabled = read_srdf(srdf, robot.model)
    spans = segment_links(robot)
    body = link_bodies(robot.model)
    n = sampled.clearance.shape[0]
    out = {}
    for k, (a, b) in enumerate(sampled.names):
        links = [frozenset((la, lb)) for la in spans[a] for lb in spans[b] if la != lb and body[la] != body[lb]]
        if not links or not all(p in disabled for p in links):
            continue
        reasons = sorted({disabled[p] or "no reason given" for p in links})
        c = sampled.clearance[:, k]
        out[frozenset((a, b))] = Exclusion(a, b, "srdf", int((c <= 0.0).sum()), n, float(c.min()),
                                           srdf_reason=f"{', '.join(reasons)} in {Path(srdf).name}")
    return out


def _location(path: Path, spec_path: Path | None) -> str:
    """A file as a spec entry: {package, path} inside example-robot-data's share folder, else a path."""
    share = package_share("example-robot-data")
    if share is not None and path.is_relative_to(share.resolve()):
        return f'{{ package = "example-robot-data", path = {toml_str(str(path.relative_to(share.resolve())))} }}'
    if spec_path is not None:
        return toml_str(os.path.relpath(path, Path(spec_path).resolve().parent))
    return toml_str(str(path))


def _vec(x) -> str:
    return "[" + ", ".join(toml_number(v) for v in x) + "]"


def _radius(r: float) -> str:
    """The radius rounded up by the endpoints' rounding error, so a written capsule still encloses."""
    step = 10.0 ** -DIGITS
    return toml_number(np.ceil((float(r) + 0.5 * np.sqrt(3.0) * step) / step) * step)


def spec_text(gen: GeneratedSkeleton, spec_path: str | Path | None = None, name: str | None = None,
              command: str | None = None) -> str:
    """The robot.toml of a generated skeleton (see :meth:`GeneratedSkeleton.toml`)."""
    src, robot = gen.source, gen.robot
    spec_path = None if spec_path is None else Path(spec_path)
    command = "wbc skeleton" if command is None else " ".join(string("command", command).split())
    lines = [f"# Generated by `{command}` from {src.path.name}: {len(gen.fits)} segments, {len(gen.pairs)} pairs "
             f"({gen.samples} random samples, d_start {gen.d_start:.2f} m). Review it, then edit freely.",
             f"name = {toml_str(name or robot.name)}",
             f"urdf = {_location(src.path, spec_path)}"]
    extra_dirs = [d for d in src.package_dirs if d not in default_package_dirs(src.path)]
    if extra_dirs:
        lines.append("package_dirs = [" + ", ".join(_location(d, spec_path) for d in extra_dirs) + "]")
    lines.append(f"base = {toml_str(src.base)}")
    if gen.standing:
        lines.append("# the free base has no drive: the robot stands on its soles (wbc.model.standing)")
        lines.append("unactuated = [" + ", ".join(toml_str(j) for j in robot.unactuated) + "]")
    lines.append(f"d_start = {gen.d_start:.3f}")
    if gen.unbounded:
        lines.append("# continuous joints, controlled as unbounded joints (lock wheels and casters instead)")
        lines.append("unbounded = [" + ", ".join(toml_str(j) for j in gen.unbounded) + "]")
    excl = gen.exclusions
    width = max([len(toml_str(e.a)) + len(toml_str(e.b)) for e in excl], default=0) + 5
    lines.append("# Pairs left out, each with its reason (MoveIt's collision-matrix rules, wbc.model.matrix)"
                 + (f"; reason srdf: from {gen.srdf.name}, the SRDF it started from." if gen.srdf else "."))
    lines.append("exclude = [")
    for e in excl:
        entry = f"[{toml_str(e.a)}, {toml_str(e.b)}],"
        lines.append(f"  {entry:<{width}} # {' '.join(e.why(gen.d_start).split())}")
    lines.append("]")
    if src.lock:
        lines.append("")
        lines.append("[lock]")
        lines += [f"{toml_key(j)} = {toml_number(v)}" for j, v in src.lock.items()]
    for key, values in (("effort", gen.effort), ("speed", gen.speed)):
        if values:
            lines.append("")
            lines.append(f"# {LIMIT_TABLES[key][0]} limits ({LIMIT_TABLES[key][2]}) replacing the URDF's (--{key})")
            lines.append(f"[{key}]")
            lines += [f"{toml_key(j)} = {float(v)!r}" for j, v in values.items()]
    for arm, spec in gen.arms.items():
        lines.append("")
        lines.append(f"[arms.{toml_key(arm)}]")
        lines.append("joints = [" + ", ".join(toml_str(j) for j in spec["joints"]) + "]")
        lines.append(f"tcp = {toml_str(spec['tcp'])}")
    if gen.standing:
        lines += _soles_text(gen)
    lines.append("")
    lines.append(f"# Found by wbc.model.neutral.find_neutral in {gen.neutral.iterations} steps; smallest clearance "
                 f"{gen.neutral.min_clearance:.3f} m" + "".join(f"; {f} {e * 1000:.1f} mm from its target"
                                                            for f, e in gen.neutral.tcp_error.items()) + ".")
    if gen.standing:
        lines += _standing_text(gen)
    lines.append(gen.neutral.toml().rstrip("\n"))
    for fit in gen.fits:
        c = fit.capsule
        lines.append("")
        lines.append(f"# {', '.join(fit.links)} ({fit.source}): encloses {100 * fit.enclosed:.2f} % of "
                     f"{fit.points} points, volume {fit.volume_ratio:.2f}x the convex hull"
                     + (f"; {fit.note}" if fit.note else ""))
        lines.append("[[segments]]")
        lines.append(f"name = {toml_str(fit.name)}")
        lines.append(f"frame = {toml_str(fit.frame)}")
        lines.append(f"a = {_vec(c.a)}")
        lines.append(f"b = {_vec(c.b)}")
        lines.append(f"radius = {_radius(c.radius)}")
        if _point(c):
            lines.append("allow_point = true")
    return "\n".join(lines) + "\n"


def _soles_text(gen: GeneratedSkeleton) -> list[str]:
    """The [soles.<name>] tables of a standing robot, each with where it came from."""
    lines = []
    for name, foot in gen.standing.feet.items():
        sole = foot.sole
        lines.append("")
        lines.append(f"# {foot.joint}'s body, {foot.source} shapes in frame {sole.frame} (wbc.model.standing.feet): "
                     f"the rectangle around their {len(foot.points)} lowest points (within {SOLE_BAND * 1000:g} mm "
                     "of the lowest), at the lowest; z up into the foot")
        lines.append(f"[soles.{toml_key(name)}]")
        lines.append(f"frame = {toml_str(sole.frame)}")
        lines.append(f"centre = {_vec(sole.centre)}")
        lines.append(f"size = {_vec(sole.size)}")
    return lines


def _standing_text(gen: GeneratedSkeleton) -> list[str]:
    """The comment lines on a standing robot's neutral: the posture's origin and its balance."""
    st, bal = gen.standing, gen.balance
    legs = [j for f in st.feet.values() for j in f.leg]
    lo, hi = bal.polygon.min(axis=0), bal.polygon.max(axis=0)
    where = ("its zero posture's x and y" if st.stance == 0.0 else
             f"its zero posture's x and y moved {st.stance * 1000:.1f} mm outwards along y (stance {st.stance:g} m)")
    how = (f"the hips {st.drop * 1000:.1f} mm lower than at the zero leg posture (crouch {st.crouch:g} of the leg "
           f"length {st.leg_length:.3f} m), each foot flat at {where}" if st.drop > 0
           else f"the hips at the zero leg posture's height, each foot flat at {where}" if st.stance > 0
           else f"the zero leg posture ({st.note})" if st.note else "the zero leg posture")
    names = [j for j in gen.robot.joint_names if gen.robot.limited[gen.robot.joint_index(j)]]
    return [f"# {next(iter(st.values))} and the legs ({', '.join(_compact(legs, names))}): the "
            f"standing posture of wbc.model.standing.stand, {how}; the base level over the origin at "
            f"{st.height:.4f} m, the soles on z = 0; held while the arms, torso and head were placed (the trunk from "
            "upright; the smallest clearance above is over the pairs they move), and written in full so that the "
            "soles stay on z = 0 as read back.",
            f"# Centre of mass (x, y) {_vec(bal.com[:2])} m: {bal.margin * 1000:.1f} mm inside the support polygon of "
            f"the soles (x {lo[0]:.4f} to {hi[0]:.4f}, y {lo[1]:.4f} to {hi[1]:.4f} m; centroid {_vec(bal.centre)})."]


def report_text(gen: GeneratedSkeleton) -> str:
    """The fit and pair report of a generated skeleton (see :meth:`GeneratedSkeleton.report`)."""
    w = max([len(f.name) for f in gen.fits] + [7]) + 2
    rows = [f"{'segment':<{w}}{'frame':<{w}}{'points':>8}{'enclosed':>10}{'volume':>8}  links / note"]
    for f in gen.fits:
        rows.append(f"{f.name:<{w}}{f.frame[:w - 1]:<{w}}{f.points:>8}{100 * f.enclosed:>9.2f}%"
                    f"{f.volume_ratio:>7.2f}x  {', '.join(f.links)}" + (f" ({f.note})" if f.note else ""))
    worst = min(f.enclosed for f in gen.fits)
    ratios = [f.volume_ratio for f in gen.fits if np.isfinite(f.volume_ratio)]
    counts = {r: sum(e.reason == r for e in gen.exclusions)
              for r in (*(r for r in REASONS if r != "limited" or gen.limited), *(("srdf",) if gen.srdf else ()))}
    rows.append("")
    rows.append(f"{len(gen.fits)} segments; worst enclosure {100 * worst:.2f} %; volume ratio median "
                f"{np.median(ratios):.2f}x, max {max(ratios):.2f}x")
    rows.append(f"{len(gen.pairs)} pairs kept; excluded: " + ", ".join(f"{n} {r}" for r, n in counts.items())
                + f" (of {gen.samples} samples, d_start {gen.d_start:.2f} m)")
    rows.append(f"neutral: smallest clearance {gen.neutral.min_clearance:.3f} m after {gen.neutral.iterations} steps")
    if gen.standing:
        st, bal = gen.standing, gen.balance
        soles = ", ".join(f"{n} {f.sole.size[0]:.4f} x {f.sole.size[1]:.4f} m" for n, f in st.feet.items())
        rows.append(f"standing: soles {soles}; hips {st.drop * 1000:.1f} mm lower (crouch {st.crouch:g})"
                    + (f", each foot {st.stance * 1000:.1f} mm outwards (stance {st.stance:g} m)" if st.stance else "")
                    + f", base at {st.height:.4f} m"
                    + (f" ({st.note})" if st.note else "") + f"; centre of mass {bal.margin * 1000:.1f} mm inside the "
                    "support polygon")
    near = [e for e in gen.exclusions if e.reason == "srdf" and e.srdf_reason.endswith("the sampled rules keep it")]
    if near:  # MoveIt's "Never" means never in contact for the meshes, not never within d_start
        rows.append(f"note: {len(near)} pair{'s' if len(near) > 1 else ''} the SRDF disables "
                    f"{'are' if len(near) > 1 else 'is'} kept by the sampled rules (within d_start, where the "
                    "avoidance would act): " + ", ".join(f"{e.a} / {e.b} ({e.min_clearance:.3f} m)"
                                                                            for e in near))
    return "\n".join(rows)



@dataclass(frozen=True)
class LinkEnclosure:
    """How much of one link's shape a robot's capsules enclose.

    Attributes:
        link: the URDF link.
        source: "collision" or "visual" (the link's collision shapes, else its visual ones).
        points: the number of points checked (mesh vertices, primitive polyhedra vertices).
        enclosed: the smallest fraction of them inside some capsule, over the configurations.
        gap: the largest distance (m) of a point outside every capsule, 0 when all are enclosed.
    """

    link: str
    source: str
    points: int
    enclosed: float
    gap: float


def _segment_gap(P: np.ndarray, A: np.ndarray, B: np.ndarray, r: np.ndarray) -> np.ndarray:
    """(n,) min over capsules of (distance of each point of P (n, 3) to [A, B]) - r (m)."""
    AB = B - A
    L2 = np.einsum("ij,ij->i", AB, AB)
    t = np.einsum("nij,ij->ni", P[:, None, :] - A[None], AB) / np.where(L2 > 0, L2, 1.0)
    t = np.clip(np.where(L2 > 0, t, 0.0), 0.0, 1.0)
    closest = A[None] + t[..., None] * AB[None]
    return (np.linalg.norm(P[:, None, :] - closest, axis=2) - r[None]).min(axis=1)


def enclosure(robot: Robot, configurations: int = 4, seed: int = 0, tol: float = 1e-6) -> list[LinkEnclosure]:
    """Per link with shapes, the fraction of its points inside the robot's capsules (the union of
    all of them), worst over the neutral posture and ``configurations`` random ones; a link uses
    its collision shapes, its visual ones when it has none (as :func:`wbc.model.fit.fit_capsules`)."""
    check_robot(robot)
    configurations = integer("configurations", configurations)
    seed = integer("seed", seed)
    tol = scalar("tol", tol)
    model, sk = robot.model, robot.skeleton
    collision, visual = robot.geometry("collision"), robot.geometry("visual")
    with_collision = {model.frames[go.parentFrame].name for go in collision.geometryObjects}
    chosen = [(go, "collision", collision) for go in collision.geometryObjects]
    chosen += [(go, "visual", visual) for go in visual.geometryObjects
               if model.frames[go.parentFrame].name not in with_collision]
    local = [shape_points(go.geometry) for go, _, _ in chosen]
    rng = np.random.default_rng(seed)
    qs = [robot.neutral()] + [robot.random_configuration(rng) for _ in range(configurations)]
    data = model.createData()
    worst: dict[str, list] = {}
    for q in qs:
        A, B = endpoints(robot, sk, q, data)
        for (go, source, _), pts in zip(chosen, local, strict=True):
            M = data.oMi[go.parentJoint] * go.placement
            world = pts @ M.rotation.T + M.translation
            chunks = np.array_split(world, 1 + len(world) // 4096)
            gap = np.concatenate([_segment_gap(c, A, B, sk.radius) for c in chunks])
            link = model.frames[go.parentFrame].name
            entry = worst.setdefault(link, [source, 0, 1.0, 0.0, {}])
            seen = entry[4].setdefault(go.name, [len(pts), 0])
            seen[1] = max(seen[1], int((gap > tol).sum()))
            entry[3] = max(entry[3], float(gap.max()), 0.0)
    out = []
    for link, (source, _, _, gap, per_object) in worst.items():
        n = sum(v[0] for v in per_object.values())
        bad = sum(v[1] for v in per_object.values())
        out.append(LinkEnclosure(link, source, n, 1.0 - bad / n if n else 1.0, gap if bad else 0.0))
    return out


def enclosure_text(robot: Robot, configurations: int = 4) -> str:
    """The pair table and the enclosure of each link by the robot's capsules, as text."""
    rows = enclosure(robot, configurations)
    w = max([len(r.link) for r in rows] + [4]) + 2
    lines = [f"{robot!r}", robot.skeleton.table(), "",
             f"{'link':<{w}}{'shape':<11}{'points':>8}{'enclosed':>10}{'gap (m)':>9}"]
    lines += [f"{r.link:<{w}}{r.source:<11}{r.points:>8}{100 * r.enclosed:>9.2f}%{r.gap:>9.4f}" for r in rows]
    if rows:
        lines.append(f"worst enclosure {100 * min(r.enclosed for r in rows):.2f} % over the neutral posture and "
                     f"{configurations} random configurations")
    return "\n".join(lines)
