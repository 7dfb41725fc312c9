"""The robot: a pinocchio model, its joint coupling, its skeleton and its named arms.

Any joint pinocchio has is allowed: revolute, prismatic, continuous (nq = 2, cos/sin), planar,
spherical, free-flyer, so a mobile base is a joint like the others. q follows pinocchio's
convention (``robot.nq`` may differ from ``robot.nv``): integrate with :meth:`Robot.integrate`,
difference with :meth:`Robot.difference`.

Linear couplings remove joints from the coordinates the controller sees. The model keeps every
URDF joint (``model.nq``, ``model.nv``); the controller's q and v hold the independent joints only:
``q_model = S_q q + offset`` and ``v_model = S v`` with constant matrices (``robot.coupling`` is S).
Justin's passive torso joint follows q4 = -(q2 + q3); URDF ``<mimic>`` joints are read the same
way (:mod:`wbc.model.urdf`). Jacobians, the mass matrix and generalised forces map as ``J S``,
``S^T M S`` and ``S^T tau``. A coupled joint and the joints it follows must be 1-DoF
(revolute or prismatic with limits).
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from wbc.checks import check_model, finite
from wbc.geometry import closest_points
from wbc.model.skeleton import (
    ExternalCapsule,
    Pair,
    Segment,
    Skeleton,
    SkeletonError,
    build_skeleton,
    with_external,
)
from wbc.model.urdf import UrdfSource, check_source, default_package_dirs
from wbc.model.urdf import geometry as urdf_geometry


@dataclass(frozen=True)
class Sole:
    """A foot's sole: a rectangle in the xy plane of its frame, normal along the frame's z axis
    (pointing out of the ground into the foot). centre (3,) m, in the frame; size (2,) its length
    along the frame's x and width along its y (m)."""

    name: str
    frame: str
    centre: tuple[float, float, float]
    size: tuple[float, float]


@dataclass(frozen=True)
class Arm:
    """A named arm: its joints' indices in the robot's v and its tool-centre-point frame."""

    name: str
    joints: tuple[int, ...]
    tcp: str


def _mapping(what: str, value) -> dict:
    """A dict copy of a mapping with string keys (None: empty), or a ValueError naming it."""
    if value is None:
        return {}
    if not isinstance(value, Mapping):
        raise ValueError(f"{what} must be a mapping with joint or arm names as keys, got {value!r}")
    bad = [k for k in value if not isinstance(k, str)]
    if bad:
        raise ValueError(f"{what}: keys must be names (strings), got {bad!r}")
    return dict(value)


def arm_specs(arms: Mapping[str, Mapping] | None) -> dict[str, dict]:
    """{arm: {"joints": [...], "tcp": frame}} copied from an arms mapping (None: no arms), each entry
    checked for its form (a mapping of a non-empty list of distinct joint names and a tcp); whether
    the joints and frames exist is :class:`Robot`'s check."""
    out = {}
    for arm, spec in _mapping("arms", arms).items():
        where = f"arms[{arm!r}]"
        if not arm:
            raise ValueError(f"arms: arm names must be non-empty strings, got {arm!r}")
        if not isinstance(spec, Mapping):
            raise ValueError(f"{where} must be a mapping {{'joints': [joint names], 'tcp': frame}}, got {spec!r}")
        keys = set(spec)
        if keys != {"joints", "tcp"}:
            raise ValueError(f"{where}: missing keys {sorted({'joints', 'tcp'} - keys)}, unknown keys "
                             f"{sorted(str(k) for k in keys - {'joints', 'tcp'})}; an arm has 'joints' and 'tcp'")
        names = spec["joints"]
        if isinstance(names, str) or not isinstance(names, Sequence) or not names \
                or not all(isinstance(j, str) for j in names):
            raise ValueError(f"{where}: joints must be a non-empty list of joint names, got {names!r}")
        if len(set(names)) != len(names):
            raise ValueError(f"{where}: joints lists a joint twice: {list(names)}")
        out[arm] = dict(spec)
    return out


def _link_of(model: pin.Model, j: int) -> str:
    """The name of the link that joint j moves (its first body frame), or the joint's name."""
    for f in model.frames:
        if f.parentJoint == j and f.type == pin.FrameType.BODY:
            return f.name
    return model.names[j]


def _check_inertias(model: pin.Model) -> None:
    """Every moving body (a joint's link, with the fixed links merged into it) needs mass > 0 and a
    finite, positive semi-definite rotational inertia."""
    for j in range(1, model.njoints):
        inertia = model.inertias[j]
        m, I = inertia.mass, np.asarray(inertia.inertia)
        if not (np.isfinite(m) and m > 0):
            raise ValueError(f"link {_link_of(model, j)!r} (moved by joint {model.names[j]!r}): mass {m} kg must be "
                             "> 0: give the link an <inertial> with its mass and inertia in the URDF, or make its "
                             "joint fixed")
        if not np.all(np.isfinite(I)) or np.linalg.eigvalsh(0.5 * (I + I.T))[0] < -1e-9 * max(1.0, np.trace(I)):
            raise ValueError(f"link {_link_of(model, j)!r} (moved by joint {model.names[j]!r}): rotational inertia "
                             f"{I.tolist()} kg m^2 is not positive semi-definite; fix the link's <inertia> in the URDF")


def _joint_configuration(model: pin.Model, j: int, value) -> np.ndarray:
    """A joint of several coordinates' configuration from its list in pinocchio's convention (a
    free-flyer's x y z qx qy qz qw, a planar joint's x y cos sin, a continuous joint's cos sin), its
    unit part checked to 1e-6 and normalised, or a ValueError naming the joint."""
    jm, name = model.joints[j], model.names[j]
    try:
        x = np.array(value, dtype=float)
    except (TypeError, ValueError):
        x = np.zeros(0)
    if x.shape != (jm.nq,) or not np.all(np.isfinite(x)):
        raise ValueError(f"neutral of {name!r} ({jm.shortname()}) must be its {jm.nq} coordinates in pinocchio's "
                         f"order (a free-flyer's x y z qx qy qz qw), got {value!r}")
    q = pin.neutral(model)
    q[jm.idx_q:jm.idx_q + jm.nq] = x
    if not pin.isNormalized(model, q, 1e-6):
        raise ValueError(f"neutral of {name!r}: its quaternion or (cos, sin) must have norm 1 (to 1e-6), got "
                         f"{value!r}")
    return pin.normalize(model, q)[jm.idx_q:jm.idx_q + jm.nq]


def _scalar_joint(model: pin.Model, j: int) -> bool:
    """A joint with one coordinate and one velocity (revolute or prismatic with limits)."""
    return model.joints[j].nq == 1 and model.joints[j].nv == 1


class Robot:
    """A robot of any pinocchio joints, with skeleton and optional linear joint coupling.

    Args:
        model: pinocchio model; 1-DoF joints (nq = nv = 1) must have finite limits lower < upper.
        segments, pairs, exclude: the skeleton spec, see :func:`wbc.model.skeleton.build_skeleton`.
        coupling: {coupled joint: {independent joint: coefficient}}; q_coupled = sum coeff * q_joint
            (+ coupling_offset); all of them 1-DoF joints.
        coupling_offset: {coupled joint: offset (rad or m)}, default 0.
        arms: {arm name: {"joints": [joint names], "tcp": frame name}}.
        neutral: {joint name: value (rad or m)} for the home posture of 1-DoF joints, or the list
            of a joint's coordinates for one of several (a free base's pose, x y z qx qy qz qw, for
            a standing robot); missing joints are at pinocchio's neutral configuration.
        urdf_path: where the model came from, if from a file (it must exist).
        name: the robot's name.
        source: how the model was built from its URDF (package folders, locked joints, base), see
            :class:`wbc.model.urdf.UrdfSource`; it sets urdf_path (give one of the two), and building
            it must give the model's joints. Without it, package:// URIs of urdf_path's meshes are
            looked up in the URDF's ancestor folders.
        d_start: the avoidance distance (m) the skeleton's pairs were chosen for (pairs that never
            come within it were excluded); ``robot.d_start``, None when not given.
        unactuated: the independent joints without a drive (a humanoid's free-flyer base,
            ``["root_joint"]``); the controller's torque has one entry per velocity coordinate of
            the others, ``robot.actuated``, in v's order. Default: every joint has a drive.
        soles: {name: {"frame": frame, "centre": [x, y, z], "size": [length, width]}}, the feet's
            sole rectangles (:class:`Sole`) that contacts stand on (``robot.soles``).

    Raises ValueError (:class:`wbc.SkeletonError` for the skeleton) naming the entry for anything
    it cannot work with: a model that is not a pinocchio Model or has no joints; a 1-DoF joint
    without finite position limits; a velocity or effort limit that is 0, negative or NaN (inf means
    none); a moving body (a joint's link, fixed links merged) with mass <= 0 or an inertia that is
    not positive semi-definite, or a mass matrix that is not positive definite at the neutral
    posture; coupling, arms and neutral entries that name unknown joints or frames or give values
    that are not finite numbers (bools are not numbers), a neutral value outside its joint's
    limits; two arms that list the same joint, a tcp that none of its arm's joints moves (on the
    root body); a source that is not valid (:func:`wbc.model.urdf.check_source`) or not the model's;
    and a skeleton pair whose capsules overlap at the neutral posture (exclude it, or change the
    radii or the neutral posture). A skeleton without pairs is accepted and works end to end
    (nothing to avoid).
    """

    def __init__(self, model: pin.Model, segments: Sequence[Segment],
                 pairs: Iterable[Pair | tuple[str, str]] | None = None,
                 exclude: Iterable[Pair | tuple[str, str]] = (),
                 coupling: Mapping[str, Mapping[str, float]] | None = None,
                 coupling_offset: Mapping[str, float] | None = None,
                 arms: Mapping[str, Mapping] | None = None,
                 neutral: Mapping[str, float] | None = None,
                 urdf_path: str | Path | None = None, name: str = "robot", source: UrdfSource | None = None,
                 d_start: float | None = None, unactuated: Sequence[str] = (),
                 soles: Mapping[str, Mapping] | None = None):
        check_model(model)
        if model.nv == 0:
            raise ValueError("model: has no moving joints")
        if not isinstance(name, str) or not name:
            raise ValueError(f"name must be a non-empty string, got {name!r}")
        if source is not None:
            if urdf_path is not None:
                raise ValueError(f"urdf_path and source conflict: give one (source sets urdf_path to source.path), "
                                 f"got urdf_path={urdf_path!r} and a source")
            check_source(source, model)
            urdf_path = source.path
        if urdf_path is not None:
            if not isinstance(urdf_path, str | os.PathLike) or not Path(urdf_path).is_file():
                raise ValueError(f"urdf_path: no such file {urdf_path!r}")
        self.name = name
        #: the avoidance distance (m) the pairs were chosen for, or None
        self.d_start = None if d_start is None else finite("d_start", d_start)
        if self.d_start is not None and self.d_start <= 0:
            raise ValueError(f"d_start must be > 0 (m) or None, got {d_start!r}")
        self.model = model
        self.data = model.createData()  #: a pinocchio Data for scripts and checks; each State has its own
        self.urdf_path = None if urdf_path is None else Path(urdf_path)
        if source is None and urdf_path is not None:
            source = UrdfSource(self.urdf_path, default_package_dirs(self.urdf_path))
        self.source = source  #: how the model was built from its URDF, or None
        self._geometry: dict[str, pin.GeometryModel] = {}
        model_joints = list(model.names)[1:]
        _check_inertias(model)
        for j, jname in enumerate(model_joints, start=1):
            if _scalar_joint(model, j):
                lo, hi = model.lowerPositionLimit[model.idx_qs[j]], model.upperPositionLimit[model.idx_qs[j]]
                if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi):
                    raise ValueError(f"joint {jname!r}: position limits must be finite with lower < upper, "
                                     f"got [{lo}, {hi}]")
        coupling = _mapping("coupling", coupling)
        for cj, terms in coupling.items():
            coupling[cj] = {j: finite(f"coupling of {cj!r}: coefficient of {j!r}", c)
                            for j, c in _mapping(f"coupling of {cj!r}", terms).items()}
        offset = {cj: finite(f"coupling_offset of {cj!r}", x)
                  for cj, x in _mapping("coupling_offset", coupling_offset).items()}
        for cj, terms in coupling.items():
            if cj not in model_joints:
                raise ValueError(f"coupling: unknown joint {cj!r}; joints are {model_joints}")
            if not _scalar_joint(model, model.getJointId(cj)):
                raise ValueError(f"coupling: joint {cj!r} has nq = {model.joints[model.getJointId(cj)].nq}; "
                                 "only 1-DoF joints (revolute, prismatic) can be coupled")
            for j in terms:
                if j not in model_joints or j in coupling or not _scalar_joint(model, model.getJointId(j)):
                    raise ValueError(f"coupling of {cj!r}: {j!r} must be an independent 1-DoF joint of the model")
        for cj in offset:
            if cj not in coupling:
                raise ValueError(f"coupling_offset: {cj!r} is not a coupled joint; coupled are {sorted(coupling)}")
        self.joint_names = [j for j in model_joints if j not in coupling]
        jid = {j: model.getJointId(j) for j in model_joints}
        qi, vi = [], []  # model q and v indices of the independent coordinates
        for j in self.joint_names:
            jm = model.joints[jid[j]]
            qi += range(jm.idx_q, jm.idx_q + jm.nq)
            vi += range(jm.idx_v, jm.idx_v + jm.nv)
        self.nq, self.nv = len(qi), len(vi)
        Sq, S = np.zeros((model.nq, self.nq)), np.zeros((model.nv, self.nv))
        Sq[qi, range(self.nq)] = 1.0
        S[vi, range(self.nv)] = 1.0
        self._q_col = {j: qi.index(model.joints[jid[j]].idx_q) for j in self.joint_names}
        self._v_col = {j: vi.index(model.joints[jid[j]].idx_v) for j in self.joint_names}
        self.coupling_offset = np.zeros(model.nq)
        for cj, terms in coupling.items():
            jm = model.joints[jid[cj]]
            for j, coeff in terms.items():
                Sq[jm.idx_q, self._q_col[j]] = float(coeff)
                S[jm.idx_v, self._v_col[j]] = float(coeff)
            self.coupling_offset[jm.idx_q] = float(offset.get(cj, 0.0))
        self.coupling, self.coupling_q = S, Sq
        self.coupled = bool(coupling)
        nz = np.nonzero(S)
        #: S as triplets (model column k, robot column j, S[k, j]) for the compiled kernels
        self.coupling_triplets = (nz[0].astype(np.int64), nz[1].astype(np.int64), S[nz].astype(float))
        self._q_index = np.array(qi, dtype=np.int64)
        self._v_index = np.array(vi, dtype=np.int64)
        bounded = np.zeros(model.nq, dtype=bool)
        bounded[[model.idx_qs[j] for j in range(1, model.njoints) if _scalar_joint(model, j)]] = True
        #: position limits of q (nq,), rad or m; -inf/inf for coordinates without limits
        self.lower = np.where(bounded[qi], model.lowerPositionLimit[qi], -np.inf)
        self.upper = np.where(bounded[qi], model.upperPositionLimit[qi], np.inf)
        #: (nv,) the velocity coordinates of 1-DoF joints, whose position limits are lower/upper at q_index_of_v
        self.limited = np.zeros(self.nv, dtype=bool)
        self.q_index_of_v = np.zeros(self.nv, dtype=np.int64)
        for j in self.joint_names:
            if _scalar_joint(model, jid[j]):
                self.limited[self._v_col[j]] = True
                self.q_index_of_v[self._v_col[j]] = self._q_col[j]
        #: (njoints, model.nv) bool: the columns of pinocchio's data.J that move joint i
        self.support = np.zeros((model.njoints, model.nv), dtype=np.bool_)
        for j in range(1, model.njoints):
            self.support[j] = self.support[model.parents[j]]
            self.support[j, model.idx_vs[j]:model.idx_vs[j] + model.nvs[j]] = True
        self.velocity_limit = model.velocityLimit[vi].copy()
        self.effort_limit = model.effortLimit[vi].copy()
        for j in self.joint_names:
            jm = model.joints[jid[j]]
            for what, limits, unit in (("velocity", model.velocityLimit, "rad/s or m/s"),
                                       ("effort", model.effortLimit, "N m or N")):
                x = limits[jm.idx_v:jm.idx_v + jm.nv]
                if not np.all(x > 0):  # NaN too
                    raise ValueError(f"joint {j!r}: {what} limit {x.tolist()} ({unit}) must be > 0: give the joint's "
                                     f"real limit in the URDF (<limit {what}=...>), or set model.{what}Limit to inf "
                                     "for none")
        #: (nq,) and (nv,) the name of each configuration and velocity coordinate: its joint's, with
        #: [k] for joints of several
        self.q_names, self.v_names = [""] * self.nq, [""] * self.nv
        for j in self.joint_names:
            for names, col, n in ((self.q_names, self._q_col[j], model.joints[jid[j]].nq),
                                  (self.v_names, self._v_col[j], model.joints[jid[j]].nv)):
                for k in range(n):
                    names[col + k] = j if n == 1 else f"{j}[{k}]"
        #: (nv,) the position limits of each velocity coordinate (rad or m), -inf/inf where it has none
        self.lower_v = np.where(self.limited, self.lower[self.q_index_of_v], -np.inf)
        self.upper_v = np.where(self.limited, self.upper[self.q_index_of_v], np.inf)
        #: (nv,) the torque limit of each velocity coordinate (N m or N); inf (or pinocchio's 1.8e308) for none
        self.torque_limit = np.where(self.effort_limit > 0, self.effort_limit, np.inf)
        #: (nv,) the speed limit of each velocity coordinate (rad/s or m/s); inf (or 1.8e308) for none
        self.speed_limit = np.where(self.velocity_limit > 0, self.velocity_limit, np.inf)
        #: q is a vector space (every joint 1-DoF or translational): difference is q1 - q0
        self.euclidean = all(model.joints[jid[j]].nq == model.joints[jid[j]].nv and
                             model.joints[jid[j]].shortname() != "JointModelSphericalZYX" for j in model_joints)
        self._actuation(unactuated)
        self.soles: dict[str, Sole] = {name: self._sole(name, spec) for name, spec in _mapping("soles", soles).items()}
        self.skeleton: Skeleton = build_skeleton(model, segments, pairs, exclude)
        self._in_use = False  # set when a pair evaluator is built on the skeleton (add_external refuses then)
        self.arms: dict[str, Arm] = {}
        owner: dict[int, str] = {}  # v index -> the arm that lists the joint
        for arm, spec in arm_specs(arms).items():
            self.arms[arm] = self._arm(arm, spec)
            shared = [self.v_names[k] for k in self.arms[arm].joints if k in owner]
            if shared:
                raise ValueError(f"arms[{arm!r}]: joints {shared} belong to arm {owner[self._v_col[shared[0]]]!r} "
                                 "too; an arm's joints must be its own (list a shared torso in neither arm)")
            owner.update(dict.fromkeys(self.arms[arm].joints, arm))
        self._neutral = self.reduce(pin.neutral(model))
        for j, value in _mapping("neutral", neutral).items():
            if j in self._q_col and not _scalar_joint(model, jid[j]) and model.joints[jid[j]].nq > 1:
                self._neutral[self._q_col[j]:self._q_col[j] + model.joints[jid[j]].nq] = \
                    _joint_configuration(model, jid[j], value)
                continue
            if j not in self._q_col or not _scalar_joint(model, jid[j]):
                raise ValueError(f"neutral: {j!r} must be an independent 1-DoF joint, or a joint of several "
                                 "coordinates given as their list; they are "
                                 f"{[n for n in self.joint_names if _scalar_joint(model, jid[n])]}")
            x = finite(f"neutral of {j!r}", value)
            lo, hi = self.lower[self._q_col[j]], self.upper[self._q_col[j]]
            if not lo <= x <= hi:
                raise ValueError(f"neutral of {j!r}: {x} is outside the joint's limits [{lo}, {hi}]")
            self._neutral[self._q_col[j]] = x
        self._check_dynamics()
        self._check_clearance()

    @property
    def externals(self) -> list:
        """The external capsules added with :meth:`add_external`, in order."""
        return list(self.skeleton.externals)

    def add_external(self, external: ExternalCapsule, pairs: Sequence[str] | None = None) -> None:
        """Add an external capsule (:class:`wbc.External`: a person, an object, the environment) to
        the skeleton, paired with the robot segments named in pairs (default: every segment of the
        robot; never another external). Call it before building States and controllers for this
        robot: they size their arrays by the skeleton."""
        if not isinstance(external, ExternalCapsule):
            raise ValueError(f"external must be a wbc.External, got {external!r}")
        if external.robot is not None:
            raise ValueError(f"external {external.name!r} was already added to robot {external.robot.name!r}")
        if self._in_use:
            raise ValueError(f"robot {self.name!r}: add externals before building States or controllers for it "
                             "(they size their arrays by the skeleton)")
        sk = self.skeleton
        if external.name in sk.names:
            raise ValueError(f"external: the name {external.name!r} is taken; segments are {sk.names}")
        own = [s.name for s in sk.segments[:len(sk.segments) - len(sk.externals)]]
        if pairs is None:
            pairs = own
        if isinstance(pairs, str) or not isinstance(pairs, Sequence) or not all(isinstance(n, str) for n in pairs):
            raise ValueError(f"pairs must be a list of the robot's segment names or None, got {pairs!r}")
        unknown = [n for n in pairs if n not in own]
        if unknown:
            raise ValueError(f"pairs: {unknown} are not segments of the robot; they are {own}")
        if len(set(pairs)) != len(pairs):
            raise ValueError(f"pairs lists a segment twice: {list(pairs)}")
        self.skeleton = with_external(sk, self.model, external, list(pairs))
        external.robot = self

    def _actuation(self, unactuated) -> None:
        """robot.unactuated, actuated, actuated_v and na from the unactuated joint names."""
        if isinstance(unactuated, str) or not isinstance(unactuated, Sequence) or \
                not all(isinstance(j, str) for j in unactuated):
            raise ValueError(f"unactuated must be a list of joint names, got {unactuated!r}")
        bad = [j for j in unactuated if j not in self._v_col]
        if bad:
            raise ValueError(f"unactuated: {bad} are not independent joints of the robot; they are {self.joint_names}")
        #: the independent joints without a drive, and those with one (the torque's joints, in v's order)
        self.unactuated = [j for j in self.joint_names if j in unactuated]
        self.actuated = [j for j in self.joint_names if j not in unactuated]
        #: (na,) the velocity coordinates of the actuated joints, indices into v: the controller's torque
        self.actuated_v = np.array([k for j in self.actuated for k in self.joint_dofs(j)], dtype=np.int64)
        self.actuated_v.flags.writeable = False
        self.na = int(self.actuated_v.size)  #: how many torques the drives take
        #: (nv,) bool: the velocity coordinates a drive moves
        self.actuated_mask = np.zeros(self.nv, dtype=bool)
        self.actuated_mask[self.actuated_v] = True
        self.actuated_mask.flags.writeable = False
        if self.na == 0:
            raise ValueError("unactuated: every joint is listed; the robot needs at least one drive")

    def _sole(self, name: str, spec) -> Sole:
        """The Sole of a soles entry, checked: a mapping of a frame of the model, a centre of three
        finite numbers (m) and a size of two numbers > 0 (m)."""
        where = f"soles[{name!r}]"
        if not isinstance(spec, Mapping) or set(spec) != {"frame", "centre", "size"}:
            raise ValueError(f"{where} must be a mapping {{'frame': frame, 'centre': [x, y, z], 'size': [length, "
                             f"width]}}, got {spec!r}")
        if not isinstance(spec["frame"], str) or not self.model.existFrame(spec["frame"]):
            raise ValueError(f"{where}: frame must be a frame of the model, got {spec['frame']!r}")
        centre, size = np.zeros(0), np.zeros(0)
        try:
            centre = np.array(spec["centre"], dtype=float)
        except (TypeError, ValueError):
            pass
        try:
            size = np.array(spec["size"], dtype=float)
        except (TypeError, ValueError):
            pass
        if centre.shape != (3,) or not np.all(np.isfinite(centre)):
            raise ValueError(f"{where}: centre must be three finite numbers [x, y, z] (m), got {spec['centre']!r}")
        if size.shape != (2,) or not np.all((size > 0) & np.isfinite(size)):
            raise ValueError(f"{where}: size must be two numbers > 0 [length, width] (m), got {spec['size']!r}")
        return Sole(name, spec["frame"], tuple(centre.tolist()), tuple(size.tolist()))

    def expand_torque(self, tau_a: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """The generalised force (nv,) of the drives' torques tau_a (na,), zero on the unactuated
        coordinates."""
        if out is None:
            out = np.zeros(self.nv)
        else:
            out[:] = 0.0
        out[self.actuated_v] = tau_a
        return out

    def _arm(self, arm: str, spec: dict) -> Arm:
        """The Arm of an arms entry checked by :func:`arm_specs`: its joints and tcp on this robot."""
        where = f"arms[{arm!r}]"
        joints = []
        for j in spec["joints"]:
            if j not in self._v_col:
                raise ValueError(f"{where}: unknown or coupled joint {j!r}; the robot's joints are {self.joint_names}")
            joints.append(self._v_col[j])
        tcp = spec["tcp"]
        if not isinstance(tcp, str) or not self.model.existFrame(tcp):
            raise ValueError(f"{where}: tcp must be a frame of the model, got {tcp!r}")
        parent = self.model.frames[self.model.getFrameId(tcp)].parentJoint
        if not self.support[parent][self._v_index[joints]].any():
            raise ValueError(f"{where}: tcp {tcp!r} is on link {_link_of(self.model, parent)!r}, which none of the "
                             f"arm's joints {list(spec['joints'])} moves; the tcp must be a frame at the arm's end "
                             "(not on the root body or another chain)")
        return Arm(arm, tuple(joints), tcp)

    def _check_dynamics(self) -> None:
        """The mass matrix at the neutral posture must be positive definite (else M^-1 and every
        task's damping blow up), naming the joint along its weakest direction."""
        M = pin.crba(self.model, self.data, self.full(self._neutral))
        M = np.triu(M) + np.triu(M, 1).T
        S = self.coupling
        M = S.T @ M @ S
        w, V = np.linalg.eigh(M)
        if not (np.all(np.isfinite(w)) and w[0] > 1e-12 * max(w[-1], 1.0)):
            k = int(np.argmax(np.abs(V[:, 0])))
            raise ValueError(f"the mass matrix at the neutral posture is not positive definite (smallest "
                             f"eigenvalue {w[0]:.3g}), along joint {self.v_names[k]!r}: the links it moves need "
                             "mass and inertia in the URDF")

    def neutral_clearance(self) -> np.ndarray:
        """(pairs,) each skeleton pair's clearance d - r_a - r_b (m) at the neutral posture (an
        external capsule where it is now)."""
        sk = self.skeleton
        if not sk.pairs:
            return np.zeros(0)
        data = self.model.createData()
        pin.forwardKinematics(self.model, data, self.full(self._neutral))
        A = np.array([data.oMi[int(j)].act(a) for j, a in zip(sk.joint, sk.a_joint, strict=True)])
        B = np.array([data.oMi[int(j)].act(b) for j, b in zip(sk.joint, sk.b_joint, strict=True)])
        i, j = sk.pair_index.T
        return closest_points(A[i], B[i], A[j], B[j])[4] - sk.radius[i] - sk.radius[j]

    def _check_clearance(self) -> None:
        """No pair's capsules may overlap at the neutral posture: they would stay in contact."""
        sk = self.skeleton
        clearance = self.neutral_clearance()
        for k in np.flatnonzero(~(clearance > 0)):
            p = sk.pairs[k]
            raise SkeletonError(f"pair ({p.a!r}, {p.b!r}): the capsules overlap at the neutral posture (clearance "
                                f"{clearance[k]:.3f} m) and would stay in contact; exclude the pair "
                                f"(exclude=[({p.a!r}, {p.b!r})]) or change the radii or the neutral posture")

    def geometry(self, kind: str = "visual") -> pin.GeometryModel:
        """The URDF's "visual" or "collision" shapes on this robot's model (meshes resolved through
        the source's package folders); an empty GeometryModel for a robot without a URDF. Built
        once per kind and shared: copy it before changing it."""
        if kind not in ("visual", "collision"):
            raise ValueError(f"kind must be 'visual' or 'collision', got {kind!r}")
        if kind not in self._geometry:
            self._geometry[kind] = pin.GeometryModel() if self.source is None else \
                urdf_geometry(self.model, self.source.path, kind, self.source.package_dirs)
        return self._geometry[kind]

    def joint_index(self, name: str) -> int:
        """Index in v of an independent joint's first velocity coordinate (its only one for 1-DoF)."""
        try:
            return self._v_col[name]
        except (KeyError, TypeError):
            raise ValueError(f"unknown or coupled joint {name!r}; the robot's joints are {self.joint_names}") from None

    def joint_dofs(self, name: str) -> list[int]:
        """Indices in v of all velocity coordinates of an independent joint."""
        first = self.joint_index(name)
        return list(range(first, first + self.model.joints[self.model.getJointId(name)].nv))

    def frame_id(self, name: str) -> int:
        """pinocchio frame index of a URDF frame name."""
        if not isinstance(name, str) or not self.model.existFrame(name):
            raise ValueError(f"unknown frame {name!r}; frames are {[f.name for f in self.model.frames]}")
        return self.model.getFrameId(name)

    def full(self, q: np.ndarray) -> np.ndarray:
        """Model configuration S_q q + offset (model.nq,) of the independent configuration q (nq,)."""
        return self.coupling_q @ q + self.coupling_offset if self.coupled else np.array(q, dtype=float)

    def full_velocity(self, v: np.ndarray) -> np.ndarray:
        """Model velocity S v (model.nv,) of the independent velocity v (nv,)."""
        return self.coupling @ v if self.coupled else np.array(v, dtype=float)

    def reduce(self, q_model: np.ndarray) -> np.ndarray:
        """The independent coordinates (nq,) of a model configuration (model.nq,)."""
        return np.asarray(q_model, dtype=float)[self._q_index]

    def reduce_velocity(self, v_model: np.ndarray) -> np.ndarray:
        """The independent velocity (nv,) of a model velocity (model.nv,)."""
        return np.asarray(v_model, dtype=float)[self._v_index]

    def integrate(self, q: np.ndarray, dv: np.ndarray) -> np.ndarray:
        """q (+) dv (nq,): the configuration reached from q (nq,) along the velocity dv (nv,) for 1 s
        (pinocchio's integrate on the model)."""
        if self.euclidean:
            return q + dv
        return self.reduce(pin.integrate(self.model, self.full(q), self.full_velocity(dv)))

    def difference(self, q0: np.ndarray, q1: np.ndarray) -> np.ndarray:
        """q1 (-) q0 (nv,): the velocity that integrates q0 to q1 in 1 s (pinocchio's difference)."""
        if self.euclidean:
            return np.asarray(q1, dtype=float) - q0
        return self.reduce_velocity(pin.difference(self.model, self.full(q0), self.full(q1)))

    def neutral(self) -> np.ndarray:
        """The home posture (nq,)."""
        return self._neutral.copy()

    def random_configuration(self, rng: np.random.Generator | None = None) -> np.ndarray:
        """A random configuration (nq,): uniform within the limits for 1-DoF joints; for the others
        (continuous, planar, spherical, free-flyer) the neutral configuration integrated along a
        velocity uniform in [-pi, pi] per coordinate (pinocchio's randomConfiguration returns NaN
        for joints without finite limits)."""
        if rng is not None and not isinstance(rng, np.random.Generator):
            raise ValueError(f"rng must be a numpy.random.Generator or None, got {rng!r}")
        rng = np.random.default_rng() if rng is None else rng
        q = self._neutral.copy()
        if not self.limited.all():
            q = self.integrate(q, np.where(self.limited, 0.0, rng.uniform(-np.pi, np.pi, self.nv)))
        bounded = np.isfinite(self.lower)
        q[bounded] = rng.uniform(self.lower[bounded], self.upper[bounded])
        return q

    def check_configuration(self, q, name: str = "q") -> np.ndarray:
        """q as a new contiguous float array of shape (nq,) with finite entries, or a ValueError naming it."""
        return self._check(q, name, self.nq)

    def check_velocity(self, v, name: str = "v") -> np.ndarray:
        """v as a new contiguous float array of shape (nv,) with finite entries, or a ValueError naming it."""
        return self._check(v, name, self.nv)

    def _check(self, x, name: str, n: int) -> np.ndarray:
        try:
            if isinstance(x, str | bytes) or np.asarray(x).dtype.kind in "bUSVcMm":
                raise TypeError  # bools and strings are not numbers
            arr = np.array(x, dtype=float, order="C")  # a copy: writable and contiguous, whatever x was
        except (TypeError, ValueError):
            raise ValueError(f"{name} must be an array of {n} numbers, got {x!r}") from None
        if arr.shape != (n,):
            raise ValueError(f"{name} must have shape ({n},) for robot {self.name!r}, got {arr.shape}")
        if not np.all(np.isfinite(arr)):
            raise ValueError(f"{name} must be finite, got {arr}")
        return arr

    def __repr__(self) -> str:
        return (f"Robot({self.name!r}, nq={self.nq}, nv={self.nv}, model.nq={self.model.nq}, "
                f"segments={len(self.skeleton.segments)}, pairs={len(self.skeleton.pairs)})")


def check_robot(robot, what: str = "robot") -> Robot:
    """robot if it is a :class:`wbc.Robot`, else a ValueError naming the argument what."""
    if not isinstance(robot, Robot):
        raise ValueError(f"{what} must be a wbc.Robot, got {robot!r}")
    return robot
