"""MuJoCo as a second, independent plant (``wbc.Simulator(..., engine="mujoco")``).

The robot's URDF is loaded by MuJoCo itself (``MjSpec.from_file``), so the rigid-body dynamics,
the integrator and the contacts are MuJoCo's, not pinocchio's. The URDF is given to MuJoCo without
its visual and collision shapes (MuJoCo does not resolve ``package://`` meshes, and no contact but
the capsules' is used); a link inertia MuJoCo refuses (not positive definite, or breaking the
triangle inequality: TIAGo's antennas, iCub's ankles) gets the nearest one it accepts, principal
moments raised to 1e-6 of the largest (listed in ``MujocoPlant.inertia_fixed``). On top of the URDF:

- the joint stops of the URDF limits (MuJoCo's soft limit constraints);
- one capsule geom per skeleton segment on the segment's body, and a contact pair for each
  skeleton pair: capsules that meet are pushed apart by MuJoCo's contact model (every other
  contact is off);
- each linear coupling of the robot (``Robot.coupling``, e.g. Justin's torso_4 = f(torso_2,
  torso_3), or URDF mimic joints) as a fixed tendon sum_j c_j q_j - q_c held at -offset by a
  tendon equality constraint;
- each locked joint of the robot's spec (``robot.source``: fingers, legs, heads, wheels) held at its
  value by a joint equality constraint, as stiff as the step allows;
- the controller's torque on the independent joints as generalised forces (the coupled and locked
  joints get none).

Joints: revolute, prismatic or continuous (MuJoCo's hinge and slide; a continuous joint's
(cos, sin) is MuJoCo's angle), and a base (``robot.source.base``) that is fixed, planar or free:

- a free base (pinocchio's free-flyer ``root_joint``, q = (p, quaternion x y z w), v = the root
  link's linear and angular velocity in its own frame) is MuJoCo's free joint on the root link
  (qpos = (p, quaternion w x y z), qvel = linear velocity in the world frame, angular in the
  link's): v_lin = R^T qvel_lin, and a generalised force f on the base is R f on MuJoCo's. It is
  not actuated: the controller's torque on its 6 coordinates is not applied (external forces are);
- a planar base (q = (x, y, cos, sin), v = (v_x, v_y) in the base's frame and the yaw rate) is two
  slides along the world's x and y and a hinge about z, and is actuated (a holonomic drive's
  forces and yaw torque);
- a floor (:class:`Floor`, by default under a free-base robot): a plane at ``height`` with
  MuJoCo's friction, in contact with every skeleton capsule and with the URDF's primitive
  collision shapes (spheres, boxes, cylinders); meshes are not loaded. A robot's soles
  (``robot.soles``) stand on it as thin boxes whose bottom face is the sole's rectangle, in place
  of the foot links' capsules and shapes (a capsule fitted around a foot reaches below its sole:
  34 mm on TALOS);
- ``armature``: the drives' reflected rotor inertia (kg m^2, or kg for a prismatic joint) on each
  1-DoF joint's diagonal, which URDFs leave out and the controller's model does not know.
"""

from __future__ import annotations

import tempfile
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from wbc.checks import finite, nonnegative
from wbc.model.robot import Robot
from wbc.model.urdf import locked_joints

INERTIA = ("ixx", "iyy", "izz", "ixy", "ixz", "iyz")
PRIMITIVES = ("sphere", "box", "cylinder")  #: the URDF collision shapes kept for the floor's contacts
START_DEPTH = 0.01  #: m: how far inside the floor a start state may be (a foot resting on it is a little)
SOLE_THICKNESS = 0.005  #: m: the boxes that stand for the robot's soles on the floor


@dataclass(frozen=True)
class Floor:
    """The ground of a MuJoCo plant: a plane at ``height`` (m, world z) with the sliding friction
    coefficient ``friction`` (> 0; MuJoCo's contacts of three dimensions: no torsional or rolling
    friction, a foot resists yaw through its corners' sliding friction)."""

    height: float = 0.0
    friction: float = 1.0

    def __post_init__(self):
        finite("height", self.height)
        if not finite("friction", self.friction) > 0:
            raise ValueError(f"friction must be > 0 (the sliding coefficient), got {self.friction!r}")


class Divergence(RuntimeError):
    """MuJoCo found a non-finite or huge acceleration in a step (its "Nan, Inf or huge value in QACC"
    warning) and reset its state to the model's initial one: the run is over. ``joint`` names the
    joint of the degree of freedom it reported and ``t`` (s) the plant's time at the start of that
    step, counted from the last :meth:`MujocoPlant.reset`."""

    def __init__(self, joint: str, t: float):
        self.joint, self.t = joint, t
        super().__init__(f"MuJoCo diverged at t = {t:.4f} s: a non-finite or huge acceleration at joint {joint!r} "
                         "(its state was reset, so the run cannot go on); lower the gains or the step, or check "
                         "the torques given to the plant")
_INDEX = ((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2))


def bare_urdf(path: str | Path, primitives: bool = False) -> tuple[str, list[str]]:
    """The URDF's text without visual and collision shapes (with primitives, its sphere, box and
    cylinder collision shapes kept), and with every inertia MuJoCo would refuse replaced by the
    nearest accepted one; and the names of the links whose inertia was changed."""
    root = ET.parse(str(path)).getroot()
    fixed = []
    for link in root.iter("link"):
        for tag in ("visual", "collision"):
            for el in link.findall(tag):
                shape = el.find("geometry")
                if not (primitives and tag == "collision" and shape is not None and len(shape)
                        and shape[0].tag in PRIMITIVES):
                    link.remove(el)
        inertia = link.find("inertial/inertia")
        if inertia is None:
            continue
        I = np.zeros((3, 3))
        for attr, (i, j) in zip(INERTIA, _INDEX, strict=True):
            I[i, j] = I[j, i] = float(inertia.get(attr, 0.0))
        w, V = np.linalg.eigh(I)
        floor = max(1e-9, 1e-6 * w[-1])
        if w[0] >= floor and w[0] + w[1] >= w[2] * (1.0 + 1e-6):
            continue
        w = np.maximum(w, floor)
        w[2] = min(w[2], (w[0] + w[1]) * (1.0 - 1e-6))
        I = V @ np.diag(w) @ V.T
        for attr, (i, j) in zip(INERTIA, _INDEX, strict=True):
            inertia.set(attr, repr(float(I[i, j])))
        fixed.append(link.get("name"))
    return ET.tostring(root, encoding="unicode"), fixed


class MujocoPlant:
    """The robot in MuJoCo, stepped at ``dt``.

    Args:
        robot: the robot; it needs the URDF it was loaded from (``robot.urdf_path``).
        dt: the step (s).
        contacts: capsule contacts of the skeleton pairs.
        floor: a :class:`Floor`; True (the default) gives a free-base robot ``Floor()`` and any
            other none; None or False: no floor.
        armature: the drives' reflected inertia on every 1-DoF joint of the model (a number, or
            one per joint of ``robot.model`` after its base: kg m^2 or kg), >= 0.
    """

    def __init__(self, robot: Robot, dt: float, contacts: bool = True, floor: Floor | bool | None = True,
                 armature=0.0):
        import mujoco

        if getattr(robot, "urdf_path", None) is None:
            raise ValueError("engine 'mujoco' needs the robot's URDF: build the Robot with urdf_path=...")
        self.robot, self.dt = robot, float(dt)
        model = robot.model
        self.base = _base(model)  #: "fixed", "planar" or "free"
        self._linear = 3 if self.base == "free" else 2  # the base's linear velocity coordinates (planar: x, y)
        first = 1 if self.base == "fixed" else 2
        for j in range(first, model.njoints):
            jm = model.joints[j]
            if jm.nv != 1 or jm.nq not in (1, 2):
                raise ValueError(f"engine 'mujoco': joint {model.names[j]!r} ({jm.shortname()}) is not a 1-DoF "
                                 "revolute, prismatic or continuous joint; only those (and a planar or free "
                                 "root_joint) are mapped to MuJoCo")
        if floor is True:
            floor = Floor() if self.base == "free" else None
        if floor is not None and floor is not False and not isinstance(floor, Floor):
            raise ValueError(f"floor must be a wbc.sim.mujoco_plant.Floor, True, False or None, got {floor!r}")
        self.floor = floor or None  #: the Floor, or None
        joints = [model.names[j] for j in range(first, model.njoints)]
        armature = nonnegative("armature", armature, len(joints))
        #: {joint: value} of the joints the spec locks, held by equality constraints
        self.locked = locked_joints(robot.source) if robot.source is not None else {}
        text, self.inertia_fixed = bare_urdf(robot.urdf_path, primitives=self.floor is not None)
        with tempfile.TemporaryDirectory() as tmp:
            bare = Path(tmp) / Path(robot.urdf_path).name
            bare.write_text(text)
            spec = mujoco.MjSpec.from_file(str(bare))
        spec.compiler.balanceinertia = True
        spec.option.timestep = self.dt
        spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
        spec.compiler.fusestatic = False
        for jnt in spec.joints:
            jnt.armature, jnt.frictionloss = 0.0, 0.0
            jnt.damping = np.zeros(3)
            jnt.solref_limit = [2.0 * self.dt, 1.0]  # stops as stiff as the step allows
        for name, value in zip(joints, armature, strict=True):
            spec.joint(name).armature = float(value)
        shapes = []  # the URDF's primitive collision shapes (none without a floor)
        for k, geom in enumerate(spec.geoms):
            geom.contype, geom.conaffinity = 0, 0
            geom.mass, geom.density = 0.0, 0.0  # the URDF's inertias are the bodies' (a link without one stays light)
            geom.name = geom.name or f"wbc_urdf_shape_{k}"
            shapes.append(geom.name)
        self._add_base(spec, mujoco)
        if contacts:
            self._add_capsules(spec, mujoco)
        if self.floor is not None:
            feet = {model.frames[robot.frame_id(sole.frame)].parentJoint for sole in robot.soles.values()}
            feet_bodies = {body_of(spec, self.robot, self.base, j).name for j in feet}
            capsules = [f"wbc_{seg.name}" for seg in robot.skeleton.segments
                        if model.frames[model.getFrameId(seg.frame)].parentJoint not in feet] if contacts else []
            shapes = [g for g in shapes if spec.geom(g).parent.name not in feet_bodies]
            self._add_floor(spec, mujoco, capsules + shapes + self._add_soles(spec, mujoco))
        self._add_couplings(spec, mujoco)
        for name, value in self.locked.items():
            eq = spec.add_equality(type=mujoco.mjtEq.mjEQ_JOINT, name1=name, data=np.r_[value, np.zeros(11)])
            eq.solref = [2.0 * self.dt, 1.0]
        self.model = spec.compile()
        self.data = mujoco.MjData(self.model)
        self._mj = mujoco
        self.time = 0.0  #: the plant's time (s) since the last reset
        m = self.model
        missing = [n for n in joints if mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n) < 0]
        if missing:
            raise ValueError(f"engine 'mujoco': MuJoCo's model of the URDF has no joints {missing}")
        ids = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n) for n in joints]
        js = list(range(first, model.njoints))
        scalar = [k for k, j in enumerate(js) if model.joints[j].nq == 1]
        angle = [k for k, j in enumerate(js) if model.joints[j].nq == 2]
        #: pinocchio model q index -> MuJoCo qpos index, for 1-coordinate joints and for continuous
        #: joints (their (cos, sin) at q index, q index + 1, MuJoCo's angle at qpos index)
        self.qpos = np.array([model.idx_qs[js[k]] for k in scalar], dtype=np.int64), \
            np.array([m.jnt_qposadr[ids[k]] for k in scalar], dtype=np.int64)
        self.angle = np.array([model.idx_qs[js[k]] for k in angle], dtype=np.int64), \
            np.array([m.jnt_qposadr[ids[k]] for k in angle], dtype=np.int64)
        #: (model.nv,): MuJoCo's dof index of each pinocchio model velocity coordinate (the base's: of
        #: MuJoCo's base joint, in pinocchio's order)
        self.dof = np.empty(model.nv, dtype=np.int64)
        self.dof[[model.idx_vs[j] for j in js]] = [m.jnt_dofadr[i] for i in ids]
        if self.base == "free":
            free = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, "root_joint")
            self._base_qpos, self.dof[:6] = int(m.jnt_qposadr[free]), m.jnt_dofadr[free] + np.arange(6)
        elif self.base == "planar":
            axes = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, f"root_joint_{a}") for a in ("x", "y", "yaw")]
            self._base_qpos = np.array([m.jnt_qposadr[i] for i in axes])
            self.dof[:3] = [m.jnt_dofadr[i] for i in axes]
        #: (robot.nv,) whether the controller's torque is applied on the coordinate (all but a free base's)
        self.actuated = np.ones(robot.nv, dtype=bool)
        if self.base == "free":
            self.actuated[:6] = False
        self._locked_qpos = [(m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n)], v)
                             for n, v in self.locked.items()]

    def _add_base(self, spec, mujoco) -> None:
        """MuJoCo's joints of a free or planar base on the root link's body (the URDF's root link,
        the world's first child)."""
        if self.base == "fixed":
            return
        body = spec.worldbody.first_body()
        if np.any(np.asarray(body.pos) != 0.0) or np.any(np.asarray(body.quat) != [1.0, 0.0, 0.0, 0.0]):
            raise ValueError(f"engine 'mujoco': the URDF's root link is fixed to {body.name!r} at an offset (a 'world' "
                             f"link?); a {self.base} base must be on the root link itself: make {body.name!r} the "
                             "URDF's root")
        if self.base == "free":
            body.add_freejoint().name = "root_joint"
            return
        for axis, kind, direction in (("x", mujoco.mjtJoint.mjJNT_SLIDE, [1, 0, 0]),
                                      ("y", mujoco.mjtJoint.mjJNT_SLIDE, [0, 1, 0]),
                                      ("yaw", mujoco.mjtJoint.mjJNT_HINGE, [0, 0, 1])):
            body.add_joint(name=f"root_joint_{axis}", type=kind, axis=direction)

    def _add_floor(self, spec, mujoco, geoms: list[str]) -> None:
        """The floor plane, in contact (sliding friction) with each of the named geoms."""
        f = self.floor
        taken = {g.name for g in spec.geoms}
        floor = "wbc_floor"
        while floor in taken:  # a segment named "floor" has the capsule wbc_floor
            floor += "_"
        self._floor_geom = floor
        spec.worldbody.add_geom(name=floor, type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0.0, 0.0, 1.0],
                                pos=[0.0, 0.0, f.height], contype=0, conaffinity=0)
        mu = float(f.friction)
        for name in geoms:
            spec.add_pair(geomname1=floor, geomname2=name, condim=3, friction=[mu, mu, 0.0, 0.0, 0.0],
                          solref=[2.0 * self.dt, 1.0])


    def _add_soles(self, spec, mujoco) -> list[str]:
        """A thin box (SOLE_THICKNESS) per sole of the robot (``robot.soles``), its bottom face the
        sole's rectangle, on the body that moves the sole's frame; their names."""
        model, names = self.robot.model, []
        for sole in self.robot.soles.values():
            frame = model.frames[self.robot.frame_id(sole.frame)]
            X = frame.placement
            h = SOLE_THICKNESS / 2
            quat = np.zeros(4)
            mujoco.mju_mat2Quat(quat, np.ascontiguousarray(X.rotation).ravel())
            name = f"wbc_sole_{sole.name}"
            body_of(spec, self.robot, self.base, frame.parentJoint).add_geom(
                name=name, type=mujoco.mjtGeom.mjGEOM_BOX, size=[sole.size[0] / 2, sole.size[1] / 2, h],
                pos=X.act(np.asarray(sole.centre) + [0.0, 0.0, h]), quat=quat, contype=0, conaffinity=0,
                mass=0.0, density=0.0)
            names.append(name)
        return names

    def _add_capsules(self, spec, mujoco) -> None:
        """The skeleton's capsules and pairs (:func:`add_capsules`)."""
        add_capsules(spec, mujoco, self.robot, self.dt, self.base)

    def _add_couplings(self, spec, mujoco) -> None:
        """q_c = sum_j c_j q_j + offset as the tendon sum_j c_j q_j - q_c = -offset, held."""
        robot, model = self.robot, self.robot.model
        Sq = robot.coupling_q
        independent = set(robot.joint_names)
        source = {robot._q_col[n]: n for n in robot.joint_names}  # robot q column -> its joint
        for j in range(1, model.njoints):
            name = model.names[j]
            if name in independent:
                continue
            k = model.idx_qs[j]
            tendon = spec.add_tendon(name=f"wbc_coupling_{name}")
            tendon.wrap_joint(name, -1.0)
            for col in np.flatnonzero(Sq[k]):
                tendon.wrap_joint(source[col], float(Sq[k, col]))
            eq = spec.add_equality(type=mujoco.mjtEq.mjEQ_TENDON, name1=f"wbc_coupling_{name}",
                                   data=np.r_[-robot.coupling_offset[k], np.zeros(11)])
            eq.solref = [2.0 * self.dt, 1.0]  # as stiff as the step allows: the coupling is a gear

    def reset(self, q: np.ndarray, v: np.ndarray, check: bool = True) -> None:
        """Set the state: q (nq,), v (nv,) in the robot's coordinates; with a floor, a state more
        than START_DEPTH inside it is refused unless check is False."""
        d = self.data
        d.qpos[:] = 0.0
        d.qvel[:] = 0.0
        qm = self.robot.full(q)
        d.qpos[self.qpos[1]] = qm[self.qpos[0]]
        d.qpos[self.angle[1]] = np.arctan2(qm[self.angle[0] + 1], qm[self.angle[0]])
        for adr, value in self._locked_qpos:
            d.qpos[adr] = value
        vm = self.robot.full_velocity(v)
        if self.base != "fixed":
            n = self._linear
            vm[:n] = self._base_rotation(qm)[:n, :n] @ vm[:n]  # the base's linear velocity in the world frame
            if self.base == "free":
                a = self._base_qpos
                d.qpos[a:a + 3] = qm[:3]
                d.qpos[a + 3:a + 7] = qm[[6, 3, 4, 5]]  # quaternion w x y z
            else:
                d.qpos[self._base_qpos] = qm[0], qm[1], np.arctan2(qm[3], qm[2])
        d.qvel[self.dof] = vm
        d.qacc_warmstart[:] = 0.0
        d.warning[self._mj.mjtWarning.mjWARN_BADQACC].number = 0
        self.time = 0.0
        self._mj.mj_forward(self.model, self.data)
        if self.floor is not None and check:
            self._check_above_floor()

    def on_floor(self, q: np.ndarray) -> np.ndarray:
        """q (nq,) with a free base moved along the world's z so that the lowest shape in contact with
        the floor (a capsule, a sole sphere) touches it: a standing start, the joints as in q."""
        if self.base != "free" or self.floor is None:
            raise ValueError(f"on_floor needs a free base and a floor (this plant: {self.base} base, floor "
                             f"{self.floor})")
        q = self.robot.check_configuration(q, "q").copy()
        m, d, mj = self.model, self.data, self._mj
        floor = mj.mj_name2id(m, mj.mjtObj.mjOBJ_GEOM, self._floor_geom)
        on = m.pair_geom1 == floor
        margin = m.pair_margin[on].copy()
        m.pair_margin[on] = 1e3  # every floor pair a contact, with its signed distance
        try:
            self.reset(q, np.zeros(self.robot.nv), check=False)
            lowest = min((c.dist for c in d.contact[:d.ncon] if floor in (c.geom1, c.geom2)), default=None)
        finally:
            m.pair_margin[on] = margin
        if lowest is not None:
            q[2] -= lowest
        return q

    def _check_above_floor(self) -> None:
        """Refuse a start state with a shape more than START_DEPTH inside the floor (the contact would
        throw the robot up)."""
        mj, m, d = self._mj, self.model, self.data
        floor = mj.mj_name2id(m, mj.mjtObj.mjOBJ_GEOM, self._floor_geom)
        depth, worst = 0.0, ""
        for c in d.contact[:d.ncon]:
            if floor in (c.geom1, c.geom2) and -c.dist > depth:
                depth, worst = -c.dist, mj.mj_id2name(m, mj.mjtObj.mjOBJ_GEOM, int(c.geom2 if c.geom1 == floor
                                                                                      else c.geom1))
        if depth > START_DEPTH:
            raise ValueError(f"engine 'mujoco': the start state is {depth:.3f} m inside the floor (geom {worst!r}); "
                             "raise the base (q0[2], the free base's height) so that the feet stand on it")

    def floor_forces(self, links) -> np.ndarray:
        """(len(links), 3) the floor's force on each link (N, world), summed over the link's
        contacts with the floor in the current step (MuJoCo's mj_contactForce); zeros without a
        floor."""
        mj, m, d = self._mj, self.model, self.data
        forces = np.zeros((len(links), 3))
        if self.floor is None:
            return forces
        floor = mj.mj_name2id(m, mj.mjtObj.mjOBJ_GEOM, self._floor_geom)
        body = {mj.mj_name2id(m, mj.mjtObj.mjOBJ_BODY, name): k for k, name in enumerate(links)}
        f6 = np.zeros(6)
        for i, c in enumerate(d.contact[:d.ncon]):
            if floor not in (c.geom1, c.geom2):
                continue
            other = int(c.geom2 if c.geom1 == floor else c.geom1)
            k = body.get(int(m.geom_bodyid[other]))
            if k is None:
                continue
            mj.mj_contactForce(m, d, i, f6)
            f = np.asarray(c.frame).reshape(3, 3).T @ f6[:3]  # the contact frame's rows are its axes
            forces[k] += f if c.geom2 == other else -f  # MuJoCo's force acts on geom2
        return forces

    def step(self, tau: np.ndarray, tau_ext: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Apply tau + tau_ext (nv,) N m on the independent joints for one step; the new (q, v).
        Raises :class:`Divergence` (joint, time) when MuJoCo reports a bad acceleration, instead
        of going on from the state MuJoCo reset to."""
        d = self.data
        full = np.zeros(self.robot.model.nv)
        full[self.robot._v_index] = np.where(self.actuated, tau, 0.0) + tau_ext
        if self.base != "fixed":  # a force on the base in its frame, on MuJoCo's in the world's
            n = self._linear
            full[:n] = self._world_rotation()[:n, :n] @ full[:n]
        d.qfrc_applied[:] = 0.0
        d.qfrc_applied[self.dof] = full
        self._mj.mj_step(self.model, d)
        bad = d.warning[self._mj.mjtWarning.mjWARN_BADQACC]
        if bad.number:
            m = self.model
            raise Divergence(self._mj.mj_id2name(m, self._mj.mjtObj.mjOBJ_JOINT, int(m.dof_jntid[bad.lastinfo])),
                             self.time)
        self.time += self.dt
        return self.state()

    def state(self) -> tuple[np.ndarray, np.ndarray]:
        """(q, v) in the robot's coordinates."""
        d = self.data
        qm = np.empty(self.robot.model.nq)
        qm[self.qpos[0]] = d.qpos[self.qpos[1]]
        theta = d.qpos[self.angle[1]]
        qm[self.angle[0]], qm[self.angle[0] + 1] = np.cos(theta), np.sin(theta)
        vm = d.qvel[self.dof].copy()
        if self.base != "fixed":
            qb = self._base_q()
            qm[:qb.size] = qb
            n = self._linear
            vm[:n] = self._base_rotation(qb)[:n, :n].T @ vm[:n]  # the base's linear velocity in its frame
        return self.robot.reduce(qm), self.robot.reduce_velocity(vm)

    def _base_q(self) -> np.ndarray:
        """The base's coordinates now, from MuJoCo's state, in pinocchio's convention: a free base's
        x y z qx qy qz qw (7,), a planar one's x y cos sin (4,)."""
        q = self.data.qpos
        if self.base == "free":
            a = self._base_qpos
            w = q[a + 3:a + 7] / np.linalg.norm(q[a + 3:a + 7])  # MuJoCo's w x y z
            return np.r_[q[a:a + 3], w[1:], w[0]]
        x, y, yaw = q[self._base_qpos]
        return np.array([x, y, np.cos(yaw), np.sin(yaw)])

    def _base_rotation(self, qb: np.ndarray) -> np.ndarray:
        """The base's orientation R (3, 3) in the world from its coordinates (the first of a model
        configuration, qb[:7] or qb[:4], in pinocchio's convention)."""
        if self.base == "free":
            return pin.Quaternion(qb[6], qb[3], qb[4], qb[5]).normalized().toRotationMatrix()
        c, s = qb[2], qb[3]
        return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])

    def _world_rotation(self) -> np.ndarray:
        """The base's orientation now, from MuJoCo's state."""
        return self._base_rotation(self._base_q())



def body_of(spec, robot: Robot, base: str, joint: int):
    """MuJoCo's body (in spec, an MjSpec of the robot's URDF) that pinocchio's joint moves: the
    world's for joint 0, the root link's for a free or planar base's joint 1."""
    if joint == 0:
        return spec.worldbody
    if joint == 1 and base != "fixed":
        return spec.worldbody.first_body()
    return spec.joint(robot.model.names[joint]).parent


def add_capsules(spec, mujoco, robot: Robot, dt: float, base: str = "fixed") -> None:
    """A capsule geom ``wbc_<segment>`` per skeleton segment, in the body of the segment's parent
    joint, and a contact pair per skeleton pair (as stiff as the step dt allows)."""
    model = robot.model
    sk = robot.skeleton
    for seg in sk.segments:
        frame = model.frames[model.getFrameId(seg.frame)]
        body = body_of(spec, robot, base, frame.parentJoint)
        X = frame.placement
        a, b = X.act(np.asarray(seg.a, dtype=float)), X.act(np.asarray(seg.b, dtype=float))
        shape = (dict(type=mujoco.mjtGeom.mjGEOM_SPHERE, pos=a) if np.linalg.norm(b - a) < 1e-9 else
                 dict(type=mujoco.mjtGeom.mjGEOM_CAPSULE, fromto=np.concatenate([a, b])))
        body.add_geom(name=f"wbc_{seg.name}", size=[seg.radius, 0, 0], contype=0, conaffinity=0, mass=0.0,
                      density=0.0, **shape)
    for pair in sk.pairs:
        spec.add_pair(geomname1=f"wbc_{pair.a}", geomname2=f"wbc_{pair.b}", condim=3, solref=[2.0 * dt, 1.0])

def _base(model: pin.Model) -> str:
    """"free", "planar" or "fixed": the model's first joint if it is a free-flyer or planar root_joint."""
    if model.njoints > 1:
        kind = model.joints[1].shortname()
        if kind == "JointModelFreeFlyer":
            return "free"
        if kind == "JointModelPlanar":
            return "planar"
    return "fixed"
