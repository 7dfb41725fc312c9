"""The skeleton out and in, for a planning or IK stack beside the controller: MoveIt's SRDF
disabled-collision list, a URDF whose collision geometry is the skeleton's capsules, and an
existing SRDF's disabled pairs read back (``wbc skeleton ... --srdf FILE --urdf FILE
--from-srdf FILE``; docs/bring_your_robot.md).

MoveIt, pink and pinocchio (``removeCollisionPairs``) check every pair of links that carry
collision geometry except the SRDF's ``disable_collisions`` entries; placo and pinocchio read the
collision geometry from the URDF. The skeleton's pairs are between segments, so the SRDF is written
over the links the segments stand for (:func:`segment_links`): a link pair is left enabled when any
segment pair between them is checked, and disabled, with MoveIt's reason, when every one is
excluded. A URDF has no capsule before URDF 1.1 (urdfdom 5.1, which pinocchio 3.8's parser
predates), so a capsule is written as a cylinder between two spheres, whose union is the same set;
``capsule="capsule"`` writes URDF 1.1's ``<capsule radius length>`` instead.

In the exported URDF every segment's capsule is on the link of its frame; a second segment on the
same link (a split link, or several shapes fixed to one body) gets a massless link of its own on a
fixed joint at the host link's origin, so that the SRDF written with it states the skeleton's pairs
exactly (``write(urdf=..., srdf=...)``). An SRDF written alone is for the robot's own URDF, over
its links.
"""

from __future__ import annotations

import json
import os
import re
import xml.etree.ElementTree as ET
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np
import pinocchio as pin

from wbc.model.matrix import Exclusion
from wbc.model.robot import Robot, check_robot
from wbc.model.urdf import UrdfSource, build, geometry

__all__ = ["MOVEIT_REASONS", "Exported", "LinkPairs", "host_link", "link_bodies", "link_pairs", "load", "placo_pairs",
           "read_srdf", "segment_links", "srdf_text", "urdf_text", "write"]

#: MoveIt's name of each exclusion reason (wbc.model.matrix) in an SRDF; "srdf" keeps the imported one
MOVEIT_REASONS = {"adjacent": "Adjacent", "neutral": "Default", "always": "Always", "never": "Never", "user": "User",
                  "limited": "Never"}  # limited: never in contact, the joints' limits keep the pair apart
_RANK = ("adjacent", "neutral", "always", "never", "limited", "srdf", "user")  # a link pair takes the first
CAPSULES = ("cylinder", "capsule")


def host_link(model: pin.Model, frame: str) -> tuple[str, pin.SE3]:
    """The URDF link a frame of the model is rigid in (the link itself, or the child link of a
    joint frame) and the frame's placement in that link's coordinates."""
    if not isinstance(frame, str) or not model.existFrame(frame):
        raise ValueError(f"frame: unknown frame {frame!r} of model {model.name!r}")
    fid = model.getFrameId(frame)
    k = fid
    while model.frames[k].type != pin.FrameType.BODY:
        children = [i for i, f in enumerate(model.frames) if f.parentFrame == k and f.type == pin.FrameType.BODY]
        if children:
            k = children[0]
            break
        if k == 0:
            raise ValueError(f"frame {frame!r} is the world's, and no URDF link is fixed to the world (the base is "
                             "free or planar): a segment on it is not part of the robot and cannot be exported")
        k = model.frames[k].parentFrame
    link = model.frames[k]
    return link.name, link.placement.inverse() * model.frames[fid].placement


def _shaped_links(robot: Robot) -> set[str]:
    """The links with collision shapes in the robot's URDF, or visual ones where a link has none."""
    model = robot.model
    out = set()
    for kind in ("collision", "visual"):
        for go in robot.geometry(kind).geometryObjects:
            out.add(model.frames[go.parentFrame].name)
    return out


def segment_links(robot: Robot) -> dict[str, tuple[str, ...]]:
    """{segment: the URDF links it stands for}, the links with shapes (collision, else visual: the
    ones an SRDF names) among its frame's link and the links of the same body (of the robot's
    model: locked joints fixed) that hold no segment, such as a small link a capsule was merged over;
    its frame's link alone when none has shapes."""
    check_robot(robot)
    model, sk = robot.model, robot.skeleton
    hosts = {s.name: host_link(model, s.frame)[0] for s in sk.segments}
    held = set(hosts.values())
    shaped = _shaped_links(robot)
    body = link_bodies(model)
    out = {}
    for s, j in zip(sk.segments, sk.joint, strict=True):
        host = hosts[s.name]
        rest = sorted(n for n, pj in body.items() if pj == j and n in shaped and n not in held)
        links = ([host] if host in shaped else []) + rest
        out[s.name] = tuple(links) or (host,)
    return out


def _comment(text: str) -> str:
    """text as an XML comment: no "--" inside (every "-" before another gets a space) and no
    trailing "-"; whitespace runs, newlines included, as one space."""
    text = re.sub(r"-(?=-)", "- ", " ".join(str(text).split()))
    return f"<!-- {text}{' ' if text.endswith('-') else ''} -->"


def link_bodies(model: pin.Model) -> dict[str, int]:
    """{URDF link: the joint whose body it is on} (links fixed together share one)."""
    return {f.name: f.parentJoint for f in model.frames if f.type == pin.FrameType.BODY}


def _full_bodies(robot: Robot) -> dict[str, int]:
    """:func:`link_bodies` of the robot's URDF without the spec's locks: links fixed together by the
    URDF itself share a body."""
    src = robot.source
    return link_bodies(build(UrdfSource(src.path, src.package_dirs, {}, src.base))[0])


@dataclass(frozen=True)
class LinkPairs:
    """The skeleton's collision matrix over links (:func:`link_pairs`).

    Attributes:
        order: the links the segments stand for, in segment order.
        joined: {(link a, link b): the segment pairs between them}, over links of different bodies.
        fixed: the pairs of links the URDF fixes together (one body: never checked).
        kept: the skeleton's pairs, as sets of two segment names.
    """

    order: list[str]
    joined: dict[tuple[str, str], list[tuple[str, str]]]
    fixed: list[tuple[str, str]]
    kept: set[frozenset[str]]

    def checked(self, key: tuple[str, str]) -> bool:
        """Whether any segment pair between the two links is one of the skeleton's."""
        return any(frozenset(p) in self.kept for p in self.joined[key])


def link_pairs(robot: Robot, links: Mapping[str, Sequence[str]] | None = None,
               hosts: Mapping[str, str] | None = None) -> LinkPairs:
    """The pairs of the links the segments stand for (links: {segment: its links}, default
    :func:`segment_links`), each with the segment pairs between them; hosts: {a link the export
    added: the link it is fixed to} (:attr:`Exported.hosts`). Links on one body of the robot's
    model that the URDF itself does not fix together (a locked joint between them) are in neither
    ``joined`` nor ``fixed``: the skeleton has one capsule over them and says nothing of them."""
    check_robot(robot)
    sk = robot.skeleton
    names = sk.names
    spans = segment_links(robot) if links is None else {s: tuple(links[s]) for s in names}
    urdf_body = _full_bodies(robot)
    hosts = dict(hosts or {})
    body: dict[str, int] = {}
    for s, j in zip(names, sk.joint, strict=True):
        for link in spans[s]:
            body.setdefault(link, int(j))
    order = list(dict.fromkeys(link for s in names for link in spans[s]))
    rank = {link: i for i, link in enumerate(order)}
    joined: dict[tuple[str, str], list[tuple[str, str]]] = {}
    for i, a in enumerate(names):
        for b in names[i + 1:]:
            for la in spans[a]:
                for lb in spans[b]:
                    if la != lb and body[la] != body[lb]:
                        key = (la, lb) if rank[la] < rank[lb] else (lb, la)
                        joined.setdefault(key, []).append((a, b))
    joined = {k: joined[k] for k in sorted(joined, key=lambda k: (rank[k[0]], rank[k[1]]))}
    own = {link: urdf_body[hosts.get(link, link)] for link in order}
    fixed = [(la, lb) for i, la in enumerate(order) for lb in order[i + 1:] if own[la] == own[lb]]
    return LinkPairs(order, joined, fixed, {frozenset((p.a, p.b)) for p in sk.pairs})


def _reason(text: str) -> str:
    """MoveIt's reason that text (an SRDF's, or an Exclusion's srdf_reason) starts with, else User."""
    return next((r for r in MOVEIT_REASONS.values() if text.startswith(r)), "User")


def _disable(a: str, b: str, reason: str, note: str) -> str:
    return (f"  <disable_collisions link1={quoteattr(a)} link2={quoteattr(b)} reason={quoteattr(reason)}/>  "
            + _comment(note))


def srdf_text(robot: Robot, exclusions: Sequence[Exclusion], links: Mapping[str, Sequence[str]] | None = None,
              header: str = "", hosts: Mapping[str, str] | None = None,
              keep: Mapping[frozenset[str], str] | None = None) -> str:
    """The SRDF (MoveIt's format) of the robot's collision matrix: one ``disable_collisions`` per
    pair of links no checked segment pair joins, with MoveIt's reason (the first of adjacent,
    neutral, always, never, srdf, user among its segment pairs; "srdf" keeps the reason of the SRDF
    it came from) and, in a comment, the segments and the evidence (samples, clearances).

    Args:
        robot: the robot; its skeleton's pairs are the pairs checked.
        exclusions: why each excluded segment pair is excluded (every pair of segments that is not
            a pair of the skeleton needs one): :attr:`GeneratedSkeleton.exclusions
            <wbc.model.generate.GeneratedSkeleton>` or :func:`wbc.model.matrix.explain`.
        links: {segment: its links}; default :func:`segment_links` (the robot's own URDF). Links the
            URDF fixes together are disabled among themselves as Adjacent.
        header: a line for the leading comment.
        hosts: {link the export added: its host link} (:attr:`Exported.hosts`).
        keep: {pair of links: reason} of an SRDF to start from (:func:`read_srdf`; the one a
            skeleton was generated from): each stays disabled, with its reason, where the
            skeleton would check it too (a link pair the skeleton's capsules span, with a comment).
    """
    lp = link_pairs(robot, links, hosts)
    why = {frozenset((e.a, e.b)): e for e in exclusions}
    missing = sorted({p for ps in lp.joined.values() for p in ps if frozenset(p) not in lp.kept | set(why)})
    if missing:
        raise ValueError(f"exclusions: no reason for the excluded pairs {missing[:6]}; give one Exclusion per pair "
                         "of segments the skeleton does not check (wbc.model.matrix.explain)")
    keep = dict(keep or {})
    d_start = robot.d_start or 0.0
    lines, checked, written = [], 0, set()
    for key, pairs in lp.joined.items():
        off = [p for p in pairs if frozenset(p) not in lp.kept]
        if lp.checked(key):
            on = next(p for p in pairs if frozenset(p) in lp.kept)
            if frozenset(key) in keep:
                lines.append(_disable(*key, _reason(keep[frozenset(key)]), f"as the SRDF it started from had it; the "
                                      f"skeleton checks the capsules of segments {on[0]} / {on[1]}"))
                written.add(frozenset(key))
                continue
            checked += 1
            if off:
                lines.append("  " + _comment(
                    f"{key[0]} / {key[1]} stays checked: segments {on[0]} / {on[1]} are a pair; "
                    + "; ".join(f"{a} / {b} excluded ({why[frozenset((a, b))].why(d_start)})" for a, b in off)))
            continue
        best = min((why[frozenset(p)] for p in pairs), key=lambda e: _RANK.index(e.reason))
        reason = MOVEIT_REASONS[best.reason] if best.reason != "srdf" else _reason(best.srdf_reason)
        lines.append(_disable(*key, reason, "; ".join(f"{a} / {b}: {why[frozenset((a, b))].why(d_start)}"
                                                      for a, b in pairs)))
        written.add(frozenset(key))
    for la, lb in lp.fixed:
        lines.append(_disable(la, lb, "Adjacent", "fixed together in the URDF"))
        written.add(frozenset((la, lb)))
    rest = [k for k in keep if k not in written]
    lines += [_disable(*sorted(k), _reason(keep[k]), "as the SRDF it started from had it") for k in rest]
    disabled = len(written) + len(rest)
    head = [_comment(f"Generated by wbc from the skeleton of {robot.name!r}: {len(robot.skeleton.segments)} segments "
                     f"over {len(lp.order)} links, {len(lp.kept)} segment pairs checked; {disabled} link pairs "
                     f"disabled, {checked} checked.")]
    if header:
        head.append(_comment(header))
    return "\n".join(['<?xml version="1.0" ?>', *head, f"<robot name={quoteattr(robot.name)}>", *lines, "</robot>", ""])


def placo_pairs(robot: Robot, links: Mapping[str, Sequence[str]] | None = None,
                hosts: Mapping[str, str] | None = None) -> list[list[str]]:
    """The checked link pairs (:func:`link_pairs`) as placo's ``collisions.json`` lists them
    (``RobotWrapper.load_collision_pairs``: [[link a, link b], ...], the pairs placo checks)."""
    lp = link_pairs(robot, links, hosts)
    return [list(key) for key in lp.joined if lp.checked(key)]


def read_srdf(path: str | Path, model: pin.Model | None = None) -> dict[frozenset[str], str]:
    """{frozenset of two link names: MoveIt's reason ("" when not given)} of an SRDF's
    ``disable_collisions`` entries. With the model, every link must be one of its links (a link
    name it does not know is an error listing them: the SRDF is for another robot or URDF)."""
    p = Path(path) if isinstance(path, str | os.PathLike) else None
    if p is None or not p.is_file():
        raise ValueError(f"srdf: no such file {path!r}")
    try:
        root = ET.parse(p).getroot()
    except ET.ParseError as exc:
        raise ValueError(f"srdf {str(p)!r}: not XML ({exc})") from None
    if root.tag != "robot":
        raise ValueError(f"srdf {str(p)!r}: its root element must be <robot>, got <{root.tag}>")
    if root.find("link") is not None or root.find("joint/parent") is not None:
        raise ValueError(f"srdf {str(p)!r} is a URDF (it defines links and joints), not an SRDF")
    out: dict[frozenset[str], str] = {}
    for k, e in enumerate(root.iter("disable_collisions")):
        a, b = e.get("link1"), e.get("link2")
        if not a or not b:
            raise ValueError(f"srdf {str(p)!r}: disable_collisions entry {k} needs link1 and link2, got {e.attrib}")
        if a != b:  # a reason's whitespace (newlines too) as single spaces: it is written into comments
            out[frozenset((a, b))] = " ".join(e.get("reason", "").split())
    if model is not None:
        links = {f.name for f in model.frames if f.type == pin.FrameType.BODY}
        unknown = sorted({n for pair in out for n in pair} - links)
        if unknown:
            raise ValueError(f"srdf {str(p)!r}: links {unknown[:8]}{' ...' if len(unknown) > 8 else ''} are not "
                             f"links of the URDF {model.name!r} (an SRDF for another robot?)")
    return out


@dataclass(frozen=True)
class Exported:
    """What :func:`urdf_text` wrote.

    Attributes:
        text: the URDF.
        links: {segment: (the link its capsule is on,)}, for :func:`srdf_text`.
        parts: {link: [(segment, part), ...]} the collision elements of each link in order, part
            "cylinder", "a" or "b" (the end spheres), "sphere" (a point segment) or "capsule"
            (pinocchio names them ``<link>_<index>``).
        added: the links added for second segments on a link (each on a fixed joint).
        hosts: {added link: the link it is fixed to}.
    """

    text: str
    links: dict[str, tuple[str]]
    parts: dict[str, list[tuple[str, str]]]
    added: tuple[str, ...]
    hosts: dict[str, str]


def _xyz(x) -> str:
    return " ".join(repr(float(v)) for v in x)


def _z_to(d: np.ndarray) -> np.ndarray:
    """A rotation whose z axis is the unit vector d (3,)."""
    helper = np.array([1.0, 0.0, 0.0]) if abs(d[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, d)
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(d, x), d])


def _collision(link: ET.Element, name: str, xyz, rpy, shape: str, **size) -> None:
    c = ET.SubElement(link, "collision", name=name)
    ET.SubElement(c, "origin", xyz=_xyz(xyz), rpy=_xyz(rpy))
    g = ET.SubElement(c, "geometry")
    ET.SubElement(g, shape, **{k: repr(float(v)) for k, v in size.items()})


def urdf_text(robot: Robot, capsule: str = "cylinder") -> Exported:
    """The robot's URDF with the skeleton's capsules as its only collision geometry (module
    docstring); visuals, joints and inertias as they are, relative mesh and texture file names made
    absolute (pinocchio looks for them in its package folders, other readers beside the URDF), the
    comments before the root element and the namespace prefixes kept. capsule: "cylinder" (a
    cylinder and two spheres, what urdfdom before 5.1 reads) or "capsule" (URDF 1.1's element, the
    root marked version="1.1"; length is the distance between the end spheres' centres)."""
    check_robot(robot)
    if capsule not in CAPSULES:
        raise ValueError(f"capsule must be one of {list(CAPSULES)}, got {capsule!r}")
    if robot.source is None:
        raise ValueError(f"robot {robot.name!r} was not built from a URDF: there is no URDF to export")
    src = robot.source.path
    for _, (prefix, uri) in ET.iterparse(src, events=("start-ns",)):  # keep the source's namespace prefixes
        ET.register_namespace(prefix, uri)
    tree = ET.parse(src, parser=ET.XMLParser(target=ET.TreeBuilder(insert_comments=True)))
    root = tree.getroot()
    elements = {e.get("name"): e for e in root.findall("link")}
    taken = set(elements) | {e.get("name") for e in root.findall("joint")}
    for link in elements.values():
        for c in link.findall("collision"):
            link.remove(c)
    folders = [src.parent, *robot.source.package_dirs]  # where a relative file name is found
    for e in [*root.iter("mesh"), *root.iter("texture")]:
        name = e.get("filename", "")
        if name and "://" not in name and not os.path.isabs(name):  # absolute: readers resolve relative ones
            full = next((os.path.abspath(d / name) for d in folders if (d / name).is_file()), None)  # differently
            if full is not None:
                e.set("filename", full)
    if capsule == "capsule":
        root.set("version", "1.1")  # urdfdom reads <capsule> in a URDF 1.1 only
    links: dict[str, tuple[str]] = {}
    parts: dict[str, list[tuple[str, str]]] = {}
    added: dict[str, str] = {}
    for s in robot.skeleton.segments:
        host, placement = host_link(robot.model, s.frame)
        target = host
        if host in parts:  # a second segment on this link gets a link of its own
            target = s.name if s.name not in taken else f"{s.name}_capsule"
            while target in taken:
                target += "_"
            joint = f"{target}_fixed"
            while joint in taken:
                joint += "_"
            taken |= {target, joint}
            elements[target] = ET.SubElement(root, "link", name=target)
            j = ET.SubElement(root, "joint", name=joint, type="fixed")
            ET.SubElement(j, "parent", link=host)
            ET.SubElement(j, "child", link=target)
            ET.SubElement(j, "origin", xyz="0 0 0", rpy="0 0 0")
            added[target] = host
        if target not in elements:
            raise ValueError(f"segment {s.name!r}: its frame {s.frame!r} is on link {host!r}, which the URDF "
                             f"{str(src)!r} does not define")
        a = placement.act(np.array(s.a, dtype=float))
        b = placement.act(np.array(s.b, dtype=float))
        d = b - a
        length = float(np.linalg.norm(d))
        el, mine = elements[target], parts.setdefault(target, [])
        links[s.name] = (target,)
        if length == 0.0:
            _collision(el, s.name, a, (0, 0, 0), "sphere", radius=s.radius)
            mine.append((s.name, "sphere"))
            continue
        rpy = pin.rpy.matrixToRpy(_z_to(d / length))
        mid = 0.5 * (a + b)
        if capsule == "capsule":
            _collision(el, s.name, mid, rpy, "capsule", radius=s.radius, length=length)
            mine.append((s.name, "capsule"))
            continue
        _collision(el, s.name, mid, rpy, "cylinder", radius=s.radius, length=length)
        _collision(el, f"{s.name}_a", a, (0, 0, 0), "sphere", radius=s.radius)
        _collision(el, f"{s.name}_b", b, (0, 0, 0), "sphere", radius=s.radius)
        mine += [(s.name, "cylinder"), (s.name, "a"), (s.name, "b")]
    ET.indent(tree, "  ")
    text = ET.tostring(root, encoding="unicode", xml_declaration=False)
    note = _comment(f"Collision geometry: the wbc skeleton of {robot.name!r} ({len(robot.skeleton.segments)} capsules"
                    f"{', as a cylinder and two spheres each' if capsule == 'cylinder' else ''}); the rest as in "
                    f"{src.name}.")
    return Exported('<?xml version="1.0" ?>\n' + _prolog(src) + note + "\n" + text + "\n", links, parts,
                    tuple(added), added)


def _prolog(path: Path) -> str:
    """The comments before a URDF's root element (a generator's banner), one per line."""
    head = path.read_text(errors="replace").split("<robot", 1)[0]
    return "".join(f"{m}\n" for m in re.findall(r"<!--.*?-->", head, re.S))


def write(robot: Robot, exclusions: Sequence[Exclusion], urdf: str | Path | None = None,
          srdf: str | Path | None = None, placo: str | Path | None = None, capsule: str = "cylinder",
          header: str = "", keep: Mapping[frozenset[str], str] | None = None) -> Exported | None:
    """Write the exported URDF (:func:`urdf_text`), the SRDF (:func:`srdf_text`) and placo's
    collision pairs (:func:`placo_pairs`, JSON); with the URDF, the SRDF and the pairs are over the
    exported URDF's links (exact: pinocchio's ``removeCollisionPairs`` on them leaves the
    skeleton's pairs), without it over the robot's own URDF's, where ``keep``, the disabled pairs
    of the SRDF the skeleton started from (:func:`read_srdf`), stay disabled. The files must differ
    from each other and from the robot's URDF. Returns what the URDF export placed, or None."""
    if srdf is not None and not str(srdf).endswith(".srdf"):  # pinocchio refuses another extension
        raise ValueError(f"srdf must be a file name ending in .srdf, got {str(srdf)!r}")
    outputs = {"urdf": urdf, "srdf": srdf, "placo": placo}
    given = {k: Path(v).resolve() for k, v in outputs.items() if v is not None}
    if robot.source is not None:
        for k, v in given.items():
            if v == robot.source.path.resolve():
                raise ValueError(f"{k}: {str(v)!r} is the robot's own URDF; write the export to another file")
    if len(set(given.values())) < len(given):
        raise ValueError(f"urdf, srdf and placo must be different files, got {outputs}")
    exported = None
    if urdf is not None:
        exported = urdf_text(robot, capsule)
        _write(urdf, exported.text)
    links, hosts = (None, None) if exported is None else (exported.links, exported.hosts)
    if srdf is not None:
        _write(srdf, srdf_text(robot, exclusions, links, header, hosts, None if exported is not None else keep))
    if placo is not None:
        _write(placo, json.dumps(placo_pairs(robot, links, hosts), indent=1) + "\n")
    return exported


def _write(path: str | Path, text: str) -> None:
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    p.write_text(text)


def load(robot: Robot, urdf: str | Path, srdf: str | Path | None = None) -> tuple[pin.Model, pin.GeometryModel]:
    """pinocchio's model of an exported URDF reduced as the robot's (its locked joints and base),
    so that the robot's q (``robot.full(q)``) is its configuration, and its collision model with
    every pair added and, with the SRDF, its disabled pairs removed (what MoveIt, pink and
    placo check)."""
    check_robot(robot)
    if robot.source is None:
        raise ValueError(f"robot {robot.name!r} was not built from a URDF")
    src = robot.source
    path = Path(urdf).resolve()
    if ET.parse(path).getroot().get("version") == "1.1":
        raise ValueError(f"urdf {str(path)!r} is a URDF 1.1 (capsules), which pinocchio {pin.__version__}'s urdfdom "
                         "does not read: export with capsule='cylinder' for it")
    model = build(UrdfSource(path, src.package_dirs, src.lock, src.base))[0]
    collision = geometry(model, path, "collision", src.package_dirs)
    if collision.ngeoms < len(robot.skeleton.segments):  # urdfdom drops shapes it does not know, with a message
        raise ValueError(f"urdf {str(path)!r}: pinocchio read {collision.ngeoms} collision shapes for the "
                         f"{len(robot.skeleton.segments)} capsules: not a URDF that urdf_text wrote for this robot?")
    collision.addAllCollisionPairs()
    if srdf is not None:
        pin.removeCollisionPairs(model, collision, str(srdf))
    return model, collision
