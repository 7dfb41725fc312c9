"""The robot: a pinocchio model, its joint coupling, its skeleton and its named arms.

Coupled (passive) joints are removed from the coordinates the controller sees. The model keeps
every URDF joint (``robot.model.nq``); the controller's q (``robot.nq``) holds the independent
joints only, and ``q_model = S q`` with the constant coupling matrix ``S`` (``robot.coupling``).
Justin's passive torso joint follows q4 = -(q2 + q3). Jacobians, the mass matrix and generalised
forces map as ``J S``, ``S^T M S`` and ``S^T tau``. A URDF mimic joint cannot express this (it
follows one joint only) and pinocchio 3.8 refuses ABA on mimic models, so the coupling is explicit.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from .kinematics import TreeKinematics
from .skeleton import Pair, Segment, Skeleton, build_skeleton


@dataclass(frozen=True)
class Arm:
    """A named arm: its joints' indices in the robot's q and its tool-centre-point frame."""

    name: str
    joints: tuple[int, ...]
    tcp: str


class Robot:
    """A fixed-base robot of 1-DoF joints, with skeleton and optional joint coupling.

    Args:
        model: pinocchio model (revolute or prismatic joints, all with finite limits).
        segments, pairs, exclude: the skeleton spec, see :func:`wbc.skeleton.build_skeleton`.
        coupling: {coupled joint: {independent joint: coefficient}}; q_coupled = sum coeff * q_joint.
        arms: {arm name: {"joints": [joint names], "tcp": frame name}}.
        neutral: {joint name: value (rad or m)} for the home posture; missing joints are 0.
        urdf_path: where the model came from, if from a file.
        name: the robot's name.
    """

    def __init__(self, model: pin.Model, segments: Sequence[Segment],
                 pairs: Iterable[Pair | tuple[str, str]] | None = None,
                 exclude: Iterable[Pair | tuple[str, str]] = (),
                 coupling: Mapping[str, Mapping[str, float]] | None = None,
                 arms: Mapping[str, Mapping] | None = None,
                 neutral: Mapping[str, float] | None = None,
                 urdf_path: str | Path | None = None, name: str = "robot"):
        self.name = name
        self.model = model
        self.data = model.createData()
        self.urdf_path = None if urdf_path is None else Path(urdf_path)
        self.kinematics = TreeKinematics(model)
        model_joints = list(model.names)[1:]
        for jname, lo, hi in zip(model_joints, model.lowerPositionLimit, model.upperPositionLimit, strict=True):
            if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi):
                raise ValueError(f"joint {jname!r}: position limits must be finite with lower < upper, "
                                 f"got [{lo}, {hi}]")
        coupling = dict(coupling or {})
        for cj, terms in coupling.items():
            if cj not in model_joints:
                raise ValueError(f"coupling: unknown joint {cj!r}; joints are {model_joints}")
            for j in terms:
                if j not in model_joints or j in coupling:
                    raise ValueError(f"coupling of {cj!r}: {j!r} must be an independent joint of the model")
        self.joint_names = [j for j in model_joints if j not in coupling]
        self.nq = self.nv = len(self.joint_names)
        S = np.zeros((model.nq, self.nq))
        for k, j in enumerate(self.joint_names):
            S[model.joints[model.getJointId(j)].idx_q, k] = 1.0
        for cj, terms in coupling.items():
            row = model.joints[model.getJointId(cj)].idx_q
            for j, coeff in terms.items():
                S[row, self.joint_names.index(j)] = float(coeff)
        self.coupling = S
        nz = np.nonzero(S)
        self.coupling_triplets = (nz[0].astype(np.int64), nz[1].astype(np.int64), S[nz].astype(float))
        idx = [model.joints[model.getJointId(j)].idx_q for j in self.joint_names]
        self._independent = np.array(idx, dtype=np.int64)
        self.lower = model.lowerPositionLimit[idx].copy()
        self.upper = model.upperPositionLimit[idx].copy()
        self.velocity_limit = model.velocityLimit[idx].copy()
        self.effort_limit = model.effortLimit[idx].copy()
        self.skeleton: Skeleton = build_skeleton(model, segments, pairs, exclude)
        self.arms: dict[str, Arm] = {}
        for arm, spec in (arms or {}).items():
            joints = tuple(self.joint_index(j) for j in spec["joints"])
            self.frame_id(spec["tcp"])
            self.arms[arm] = Arm(arm, joints, spec["tcp"])
        self._neutral = np.zeros(self.nq)
        for j, value in (neutral or {}).items():
            self._neutral[self.joint_index(j)] = float(value)

    def joint_index(self, name: str) -> int:
        """Index of an independent joint in q."""
        try:
            return self.joint_names.index(name)
        except ValueError:
            raise ValueError(f"unknown or coupled joint {name!r}; the robot's joints are {self.joint_names}") from None

    def frame_id(self, name: str) -> int:
        """pinocchio frame index of a URDF frame name."""
        if not self.model.existFrame(name):
            raise ValueError(f"unknown frame {name!r}; frames are {[f.name for f in self.model.frames]}")
        return self.model.getFrameId(name)

    def frame_constants(self, frame: int | str) -> tuple:
        """The constant arguments of :func:`wbc.kernels.frame_kinematics` for a frame (id or URDF
        name): its parent joint's support row and index, its placement (R, p) in that joint, and
        the coupling triplets."""
        fid = int(frame) if isinstance(frame, int | np.integer) else self.frame_id(frame)
        f = self.model.frames[fid]
        return (self.kinematics.support[f.parentJoint], int(f.parentJoint),
                np.ascontiguousarray(f.placement.rotation), np.ascontiguousarray(f.placement.translation),
                *self.coupling_triplets)

    def full(self, q: np.ndarray) -> np.ndarray:
        """Model configuration S q (model.nq,) of the independent coordinates q (nq,)."""
        return self.coupling @ q

    def reduce(self, q_model: np.ndarray) -> np.ndarray:
        """The independent coordinates (nq,) of a model configuration (model.nq,)."""
        return np.asarray(q_model)[self._independent]

    def neutral(self) -> np.ndarray:
        """The home posture (nq,): collision free, non-singular, arms in front, elbows bent."""
        return self._neutral.copy()

    def random_configuration(self, rng: np.random.Generator | None = None) -> np.ndarray:
        """Uniform sample within the joint limits (nq,)."""
        rng = np.random.default_rng() if rng is None else rng
        return rng.uniform(self.lower, self.upper)

    def check_configuration(self, q, name: str = "q") -> np.ndarray:
        """q as a contiguous float array of shape (nq,) with finite entries, or a ValueError naming it."""
        try:
            arr = np.ascontiguousarray(q, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(f"{name} must be an array of {self.nq} numbers, got {q!r}") from None
        if arr.shape != (self.nq,):
            raise ValueError(f"{name} must have shape ({self.nq},) for robot {self.name!r}, got {arr.shape}")
        if not np.all(np.isfinite(arr)):
            raise ValueError(f"{name} must be finite, got {arr}")
        return arr

    def __repr__(self) -> str:
        return (f"Robot({self.name!r}, nq={self.nq}, model.nq={self.model.nq}, "
                f"segments={len(self.skeleton.segments)}, pairs={len(self.skeleton.pairs)})")
