"""Loading a URDF into pinocchio: package directories, locked joints, the base, and ``<mimic>``
joints read into a linear coupling.

pinocchio 3.8 can build mimic joints into the model (``mimic=True``), but then ``data.J`` has
nv + 1 columns and ABA and computeMinverse refuse the model. Here the mimic joint stays an
ordinary joint of the model and becomes a coupled coordinate of :class:`wbc.Robot`:
q_mimic = multiplier q_joint + offset (URDF semantics), so it is neither dropped nor actuated.

Locked joints (fingers, legs, wheels, casters) leave the model through pinocchio's
``buildReducedModel`` at their given values; a mimic joint that follows a locked joint is locked
with it, at multiplier x value + offset.
"""

from __future__ import annotations

import fnmatch
import math
import os
import sys
import xml.etree.ElementTree as ET
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from wbc.checks import check_model, finite

BASES = ("fixed", "planar", "free")  #: how the URDF's root link is attached to the world
GEOMETRY_KINDS = ("visual", "collision")
MIN_SCALE, MAX_SCALE = 1e-6, 1e3  #: the accepted magnitudes of a mesh's scale factors


@dataclass(frozen=True)
class UrdfSource:
    """Where a model comes from and how it is reduced: everything needed to rebuild the same
    pinocchio model and its geometry models.

    Attributes:
        path: the URDF file.
        package_dirs: folders in which ``package://<name>/...`` URIs are resolved (``<dir>/<name>/...``).
        lock: {joint name: value (rad or m)} of the joints removed from the model.
        base: "fixed" (the root link is the world's), "planar" (x, y, yaw: a mobile base) or "free"; the
            base joint is called "root_joint".
    """

    path: Path
    package_dirs: tuple[Path, ...] = ()
    lock: Mapping[str, float] = field(default_factory=dict)
    base: str = "fixed"


def mimic_coupling(urdf: str | Path) -> tuple[dict[str, dict[str, float]], dict[str, float]]:
    """The URDF's mimic joints as ({mimic joint: {followed joint: multiplier}}, {mimic joint: offset})."""
    root = _parse(urdf)
    coupling: dict[str, dict[str, float]] = {}
    offset: dict[str, float] = {}
    for joint in root.iter("joint"):
        mimic = joint.find("mimic")
        if mimic is None:
            continue
        name, followed = joint.get("name"), mimic.get("joint")
        if not followed:
            raise ValueError(f"{urdf}: joint {name!r} has a <mimic> without a joint attribute")
        values = {}
        for attr, default in (("multiplier", 1.0), ("offset", 0.0)):
            try:
                values[attr] = float(mimic.get(attr, default))
            except ValueError:
                values[attr] = float("nan")
            if not math.isfinite(values[attr]):
                raise ValueError(f"{urdf}: joint {name!r}: <mimic {attr}> must be a finite number, "
                                 f"got {mimic.get(attr)!r}")
        coupling[name] = {followed: values["multiplier"]}
        offset[name] = values["offset"]
    return coupling, offset


def _parse(urdf: str | Path) -> ET.Element:
    try:
        return ET.parse(str(urdf)).getroot()
    except (ET.ParseError, OSError) as exc:
        raise ValueError(f"urdf {str(urdf)!r}: not a readable URDF (XML) file: {exc}") from None


def default_package_dirs(urdf: str | Path) -> tuple[Path, ...]:
    """The URDF's ancestor folders (``package://<name>/`` usually names a folder that holds the
    URDF, so its parent resolves it), then the share folders of the installed packages (as ROS
    finds packages: example-robot-data's meshes are ``package://example-robot-data/...``)."""
    return tuple(Path(urdf).resolve().parents) + share_dirs()


def share_dirs() -> tuple[Path, ...]:
    """The share folders of this Python environment (plain and cmeel prefixes) that exist."""
    out = []
    for root in (*sys.path, sys.prefix):
        for share in (Path(root) / "cmeel.prefix" / "share", Path(root) / "share"):
            if share.is_dir() and share.resolve() not in out:
                out.append(share.resolve())
    return tuple(out)


def expand_lock(model: pin.Model, lock: Mapping[str, float], what: str = "lock") -> dict[str, float]:
    """{joint: value} from {joint name or glob pattern (``*finger*``): value}; every key must match
    a joint of the model with one degree of freedom (revolute, prismatic, or continuous). Values
    are numbers (Python's or numpy's; not bools)."""
    check_model(model)
    values = _lock_values(what, lock)
    names = list(model.names)[1:]
    out: dict[str, float] = {}
    for key, value in values.items():
        matched = [n for n in names if fnmatch.fnmatchcase(n, key)]
        if not matched:
            raise ValueError(f"{what}: {key!r} matches no joint of the URDF; its joints are {names}")
        for n in matched:
            if model.joints[model.getJointId(n)].nv != 1:
                raise ValueError(f"{what}: joint {n!r} ({model.joints[model.getJointId(n)].shortname()}) has "
                                 f"{model.joints[model.getJointId(n)].nv} degrees of freedom; only 1-DoF joints "
                                 "can be locked")
            out[n] = value
    return out


def _lock_values(what: str, lock) -> dict[str, float]:
    """{key: value as a float} of a lock mapping, its keys strings and its values finite numbers."""
    if not isinstance(lock, Mapping):
        raise ValueError(f"{what} must be a mapping {{joint name or pattern: value}}, got {lock!r}")
    out = {}
    for key, value in lock.items():
        if not isinstance(key, str):
            raise ValueError(f"{what}: keys must be joint names or patterns, got {key!r}")
        out[key] = finite(f"{what}.{key}", value, "rad or m")
    return out


def _urdf_file(what: str, value) -> Path:
    """value as the Path of an existing file."""
    if not isinstance(value, str | os.PathLike):
        raise ValueError(f"{what} must be a path to a URDF file, got {value!r}")
    path = Path(value)
    if not path.is_file():
        raise ValueError(f"{what}: no such file {str(path)!r}")
    return path


def _folders(what: str, value) -> tuple[Path, ...]:
    """value, a list of existing folders (not a single str or Path), as resolved Paths."""
    if isinstance(value, str | os.PathLike) or not isinstance(value, Sequence):
        raise ValueError(f"{what} must be a list of folders, got {value!r}")
    dirs = []
    for d in value:
        if not isinstance(d, str | os.PathLike) or not Path(d).is_dir():
            raise ValueError(f"{what}: no such folder {d!r}")
        dirs.append(Path(d).resolve())
    return tuple(dirs)


def _root_joint(base: str, what: str = "base"):
    if not isinstance(base, str) or base not in BASES:
        raise ValueError(f"{what} must be one of {list(BASES)}, got {base!r}")
    return {"fixed": None, "planar": pin.JointModelPlanar, "free": pin.JointModelFreeFlyer}[base]


def _full_model(source: UrdfSource) -> pin.Model:
    root = _root_joint(source.base)
    try:
        if root is None:
            return pin.buildModelFromUrdf(str(source.path))
        return pin.buildModelFromUrdf(str(source.path), root(), "root_joint")
    except (RuntimeError, ValueError, TypeError) as exc:
        raise ValueError(f"urdf {str(source.path)!r}: pinocchio cannot build a model from it: {exc}") from None


def _lock_configuration(model: pin.Model, lock: Mapping[str, float]) -> tuple[list[int], np.ndarray]:
    """The joint ids to lock and the reference configuration holding their values."""
    q = pin.neutral(model)
    ids = []
    for name, value in lock.items():
        j = model.getJointId(name)
        jm = model.joints[j]
        if jm.nq == 2:  # continuous: (cos, sin)
            q[jm.idx_q:jm.idx_q + 2] = (math.cos(value), math.sin(value))
        else:
            lo, hi = model.lowerPositionLimit[jm.idx_q], model.upperPositionLimit[jm.idx_q]
            if not lo - 1e-9 <= value <= hi + 1e-9:
                raise ValueError(f"lock.{name}: {value} is outside the joint's limits [{lo}, {hi}]")
            q[jm.idx_q] = value
        ids.append(j)
    return sorted(ids), q


def _resolve_lock(source: UrdfSource, model: pin.Model, coupling: dict, offset: dict) -> dict[str, float]:
    """The lock with the mimic joints of locked joints added (at multiplier x value + offset)."""
    lock = expand_lock(model, source.lock)
    for mj, terms in coupling.items():
        (followed, mult), = terms.items()
        if followed in lock and mj not in lock:
            lock[mj] = mult * lock[followed] + offset.get(mj, 0.0)
    return lock


def _full(source: UrdfSource) -> tuple[pin.Model, dict, dict, dict[str, float]]:
    """(full model, its mimic coupling, offsets, the locked joints with their values)."""
    if not source.path.is_file():
        raise ValueError(f"urdf: no such file {str(source.path)!r}")
    coupling, offset = mimic_coupling(source.path)  # parses the XML first, for a clear message
    model = _full_model(source)
    coupling = {mj: t for mj, t in coupling.items() if model.existJointName(mj)}  # a fixed joint mimics nothing
    return model, coupling, offset, _resolve_lock(source, model, coupling, offset)


def locked_joints(source: UrdfSource) -> dict[str, float]:
    """{joint: value (rad or m)} of every joint the source locks, its patterns expanded and the
    mimic followers of locked joints added."""
    return _full(source)[3]


def build(source: UrdfSource) -> tuple[pin.Model, dict, dict]:
    """(model, mimic coupling, mimic offsets) of a source, with its locked joints removed; the mimic
    entries of locked joints are dropped."""
    model, coupling, offset, lock = _full(source)
    if lock:
        ids, q_ref = _lock_configuration(model, lock)
        model = pin.buildReducedModel(model, ids, q_ref)
    coupling = {mj: t for mj, t in coupling.items() if mj not in lock}
    offset = {mj: x for mj, x in offset.items() if mj in coupling}
    return model, coupling, offset


def geometry(model: pin.Model, urdf: str | Path, kind: str = "visual",
             package_dirs: Sequence[str | Path] = ()) -> pin.GeometryModel:
    """The URDF's visual or collision shapes attached to model (built from that URDF, reduced or
    not: shapes follow their links' frames), meshes resolved in package_dirs (a list of folders)."""
    check_model(model)
    if kind not in GEOMETRY_KINDS:
        raise ValueError(f"kind must be one of {list(GEOMETRY_KINDS)}, got {kind!r}")
    dirs = _folders("package_dirs", package_dirs)
    _check_links(model, urdf, kind)
    gtype = pin.GeometryType.VISUAL if kind == "visual" else pin.GeometryType.COLLISION
    try:
        return pin.buildGeomFromUrdf(model, str(urdf), gtype, package_dirs=[str(d) for d in dirs])
    except (RuntimeError, ValueError, OSError) as exc:
        raise ValueError(_unreadable(urdf, kind, str(exc))) from None


def _unreadable(urdf, kind: str, error: str) -> str:
    """One line for pinocchio's error loading the URDF's shapes: the mesh file and its link when the
    error names a file (coal's "Could not load resource <path>"), with the loader's reason."""
    lines = [line.strip() for line in error.splitlines() if line.strip()]
    found = next((k for k, line in enumerate(lines) if "Could not load resource" in line), None)
    if found is None:
        return (f"urdf {str(urdf)!r}: its {kind} shapes cannot be loaded ({' '.join(lines)}); list the folders "
                "that hold the packages its package:// URIs name in package_dirs")
    path = lines[found].split("Could not load resource", 1)[1].strip()
    reason = lines[found + 1] if found + 1 < len(lines) and not lines[found + 1].startswith("Hint") else "unreadable"
    links = [(link, mesh) for link, mesh in _meshes(urdf, kind) if Path(mesh.split("://")[-1]).name == Path(path).name]
    where = f"link {links[0][0]!r}: its {kind} mesh {links[0][1]!r}" if links else f"a {kind} mesh"
    return (f"urdf {str(urdf)!r}: {where} cannot be read from {path!r} ({reason.rstrip('.')}); fix or replace the "
            "file, or list the folders that hold the packages its package:// URIs name in package_dirs")


def _meshes(urdf, kind: str) -> list[tuple[str, str]]:
    """(link, mesh filename) of every mesh of the kind in the URDF; [] if it does not parse."""
    try:
        root = ET.parse(str(urdf)).getroot()
    except (ET.ParseError, OSError):
        return []
    return [(str(link.get("name")), str(mesh.get("filename")))
            for link in root.iter("link") for shape in link.findall(kind) for mesh in shape.iter("mesh")]


def _check_links(model: pin.Model, urdf, kind: str) -> None:
    """Every link of the URDF with shapes of the kind must be a frame of the model (a model built
    from another URDF has other links), and every mesh scale 3 numbers with magnitudes in
    [MIN_SCALE, MAX_SCALE] (urdfdom drops a shape whose scale does not parse, without an error);
    a URDF that does not parse is left to pinocchio."""
    try:
        root = ET.parse(str(urdf)).getroot()
    except (ET.ParseError, OSError):
        return
    missing = [link.get("name") for link in root.iter("link")
               if link.find(kind) is not None and not model.existFrame(str(link.get("name")))]
    if missing:
        raise ValueError(f"model does not match urdf {str(urdf)!r}: its links {missing} with {kind} shapes are not "
                         "frames of the model; pass the model built from this URDF (load_urdf)")
    for link in root.iter("link"):
        for mesh in (m for shape in link.findall(kind) for m in shape.iter("mesh")):
            text = mesh.get("scale", "1 1 1")
            try:
                scale = [abs(float(x)) for x in text.split()]
            except ValueError:
                scale = []
            if len(scale) != 3 or not all(MIN_SCALE <= x <= MAX_SCALE for x in scale):
                raise ValueError(f"urdf {str(urdf)!r}: link {link.get('name')!r}: its {kind} mesh "
                                 f"{mesh.get('filename')!r} has scale {text!r}; a scale is 3 numbers whose "
                                 f"magnitudes are in [{MIN_SCALE:g}, {MAX_SCALE:g}] (a mesh in mm: \"0.001 0.001 "
                                 "0.001\")")


def load_urdf(urdf: str | Path, package_dirs: Sequence[str | Path] = (), lock: Mapping[str, float] | None = None,
              base: str = "fixed") -> tuple[pin.Model, dict, dict]:
    """(pinocchio model, mimic coupling, mimic offsets) of a URDF file, with the joints in lock
    removed at their values and the root link attached as base says (see :class:`UrdfSource`)."""
    source = source_of(urdf, package_dirs, lock, base)
    return build(source)


def source_of(urdf: str | Path, package_dirs: Sequence[str | Path] = (), lock: Mapping[str, float] | None = None,
              base: str = "fixed") -> UrdfSource:
    """A validated :class:`UrdfSource`; package_dirs default to the URDF's ancestor folders."""
    urdf = _urdf_file("urdf", urdf)
    dirs = _folders("package_dirs", package_dirs)
    if lock is not None:
        _lock_values("lock", lock)
    _root_joint(base)
    return UrdfSource(urdf.resolve(), dirs + default_package_dirs(urdf), dict(lock or {}), base)


def check_source(source, model: pin.Model | None = None, what: str = "source") -> UrdfSource:
    """source if it is a valid :class:`UrdfSource` (a hand-built one too: its path a file, its
    package_dirs folders, its lock a mapping of numbers, its base one of BASES) and, given a model,
    the source of that model (building the source gives the model's joints)."""
    if not isinstance(source, UrdfSource):
        raise ValueError(f"{what} must be a wbc.model.urdf.UrdfSource or None, got {source!r}")
    _urdf_file(f"{what}.path", source.path)
    _folders(f"{what}.package_dirs", source.package_dirs)
    _lock_values(f"{what}.lock", source.lock)
    _root_joint(source.base, f"{what}.base")
    if model is not None:
        try:
            built = build(source)[0]
        except ValueError as exc:
            raise ValueError(f"{what}: {exc}") from None
        if list(built.names) != list(model.names):
            raise ValueError(f"{what} does not match the model: {str(source.path)!r} (base {source.base!r}, lock "
                             f"{dict(source.lock)}) builds the joints {list(built.names)[1:]}, the model has "
                             f"{list(model.names)[1:]}; pass the source the model was built from")
    return source


def example_robot_data() -> Path | None:
    """The ``robots`` folder of an installed example-robot-data (its URDFs and meshes, under
    share/example-robot-data/robots; the package has no Python loader), or None."""
    share = package_share("example-robot-data")
    return None if share is None else share / "robots"


def package_share(package: str) -> Path | None:
    """The share/<package> folder of an installed package (cmeel or plain prefix), or None."""
    return next((share / package for share in share_dirs() if (share / package).is_dir()), None)
