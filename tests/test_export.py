"""The skeleton out and in (wbc.model.export, ``wbc skeleton --srdf --urdf --placo --from-srdf``):
pinocchio's removeCollisionPairs on the exported URDF and SRDF leaves exactly the skeleton's pairs
and coal's distances on the exported capsules equal the controller's clearances, for every shipped
robot; the SRDF alone is right for the robot's own URDF; pink and placo run on the exported files;
an imported SRDF's disabled pairs are excluded."""

from __future__ import annotations

import json
import os
import re
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import wbc
from wbc.cli import main
from wbc.model import export
from wbc.model.generate import skeleton_from_urdf
from wbc.model.matrix import explain
from wbc.model.urdf import example_robot_data, geometry

SAMPLES = 100  #: random configurations for the reasons (the pairs do not depend on them)
GJK_TOLERANCE = 1e-10  #: coal's default 1e-6 leaves errors of 1e-6 m; 1e-14 made GJK fail on a cylinder pair


def exported(robot, folder: Path, capsule: str = "cylinder"):
    """(exported URDF's model, its collision model after the SRDF, {geometry name: segment}, Exported)."""
    urdf, srdf = folder / f"{robot.name}.urdf", folder / f"{robot.name}.srdf"
    out = export.write(robot, explain(robot, samples=SAMPLES), urdf=urdf, srdf=srdf, capsule=capsule)
    model, gm = export.load(robot, urdf, srdf)
    segment = {f"{link}_{k}": seg for link, parts in out.parts.items() for k, (seg, _) in enumerate(parts)}
    return model, gm, segment, out


def pair_of(gm, segment, cp) -> frozenset[str]:
    return frozenset((segment[gm.geometryObjects[cp.first].name], segment[gm.geometryObjects[cp.second].name]))


@pytest.mark.parametrize("name", wbc.robots.available())
def test_the_exported_urdf_and_srdf_give_pinocchio_the_skeletons_pairs_and_clearances(name, tmp_path):
    """Exactly the skeleton's pairs survive removeCollisionPairs, each as its 3 x 3 cylinder and
    sphere pairs; at the neutral posture and 10 random configurations, the smallest of coal's
    distances per pair equals PairEvaluator.clearances() to 1e-9 m wherever the capsules are apart
    (coal's penetration depth of a union is not a capsule's signed distance)."""
    robot = wbc.robots.load(name)
    model, gm, segment, out = exported(robot, tmp_path)
    pairs = [pair_of(gm, segment, cp) for cp in gm.collisionPairs]
    want = {frozenset((p.a, p.b)) for p in robot.skeleton.pairs}
    assert set(pairs) == want
    parts = {s.name: 1 if s.length == 0.0 else 3 for s in robot.skeleton.segments}  # a sphere; a cylinder and 2
    assert len(pairs) == sum(parts[p.a] * parts[p.b] for p in robot.skeleton.pairs)
    data, gd = model.createData(), pin.GeometryData(gm)
    for request in gd.distanceRequests:
        request.gjk_tolerance = GJK_TOLERANCE
    state = wbc.State(robot)
    rng = np.random.default_rng(1)
    compared = 0
    for q in [robot.neutral()] + [robot.random_configuration(rng) for _ in range(10)]:
        state.update(q, np.zeros(robot.nv))
        ours = state.evaluator.clearances()
        pin.computeDistances(model, data, gm, gd, robot.full(q))
        coal_min: dict[frozenset[str], float] = {}
        for k, key in enumerate(pairs):
            coal_min[key] = min(coal_min.get(key, np.inf), gd.distanceResults[k].min_distance)
        for k, p in enumerate(robot.skeleton.pairs):
            if ours[k] > 0.0:
                assert abs(coal_min[frozenset((p.a, p.b))] - ours[k]) < 1e-9, (p, ours[k])
                compared += 1
    assert compared > 5 * len(want)


@pytest.mark.parametrize("name", ["g1", "icub"])
def test_the_srdf_alone_is_for_the_robots_own_urdf(name, tmp_path):
    """Written without --urdf, the SRDF names the robot's own links (G1's and iCub's split links,
    several segments on one link, included): pinocchio on the URDF's own collision meshes keeps a
    link pair exactly when some segment pair between the links is the skeleton's; a link pair
    left checked that way says so in a comment."""
    robot = wbc.robots.load(name)
    srdf = tmp_path / "own.srdf"
    export.write(robot, explain(robot, samples=SAMPLES), srdf=srdf)
    gm = pin.GeometryModel(robot.geometry("collision"))
    gm.addAllCollisionPairs()
    pin.removeCollisionPairs(robot.model, gm, str(srdf))
    frames = robot.model.frames
    link = [frames[go.parentFrame].name for go in gm.geometryObjects]
    left = {frozenset((link[cp.first], link[cp.second])) for cp in gm.collisionPairs}
    lp = export.link_pairs(robot)
    with_shapes = set(link)
    for key in lp.joined:
        if key[0] in with_shapes and key[1] in with_shapes:
            assert (frozenset(key) in left) == lp.checked(key), key
    for a, b in (tuple(x) for x in left):
        assert (a, b) in lp.joined or (b, a) in lp.joined or a not in lp.order or b not in lp.order
    text = srdf.read_text()
    assert "stays checked" in text  # the split links' pairs that a link-level SRDF cannot drop
    assert export.read_srdf(srdf, robot.model)  # it reads back, every link the URDF's


def test_reasons_are_moveits_with_their_evidence(tmp_path):
    """Every disable_collisions of a generated robot carries one of MoveIt's reasons and, in its
    comment, the sample count; adjacent pairs are Adjacent, the spec's never pairs Never."""
    robot = wbc.robots.load("talos")
    srdf = tmp_path / "talos.srdf"
    export.write(robot, explain(robot, samples=SAMPLES), srdf=srdf)
    entries = list(ET.parse(srdf).getroot().iter("disable_collisions"))
    reasons = {e.get("reason") for e in entries}
    assert reasons <= set(export.MOVEIT_REASONS.values()) and {"Adjacent", "Never"} <= reasons
    text = srdf.read_text()
    assert f"in all {SAMPLES} samples" in text
    lp = export.link_pairs(robot)
    assert len(entries) == sum(not lp.checked(k) for k in lp.joined) + len(lp.fixed)


def test_visuals_joints_and_inertias_are_untouched(tmp_path):
    """The exported URDF differs from the robot's only in its collision elements (and the links it
    adds for a second segment on a link); its model has the same joints, inertias and frames."""
    robot = wbc.robots.load("g1")
    model, _, _, out = exported(robot, tmp_path)
    original, ours = ET.parse(robot.source.path).getroot(), ET.parse(tmp_path / "g1.urdf").getroot()
    assert set(out.added) == {"left_wrist_yaw_link_2", "left_wrist_yaw_link_3", "right_wrist_yaw_link_2",
                              "right_wrist_yaw_link_3"}

    def without_collisions(root, skip=()):
        items = []
        for e in root:
            if e.get("name") in skip or (e.tag == "joint" and e.get("name", "").removesuffix("_fixed") in skip):
                continue
            copy = ET.fromstring(ET.tostring(e))
            for c in copy.findall("collision"):
                copy.remove(c)
            items.append(ET.tostring(copy).replace(b" ", b"").replace(b"\n", b""))
        return items

    assert without_collisions(original) == without_collisions(ours, out.added)
    ref = robot.model
    assert list(model.names) == list(ref.names)
    for a, b in zip(model.inertias, ref.inertias, strict=True):
        np.testing.assert_allclose(a.toDynamicParameters(), b.toDynamicParameters(), atol=1e-12)
    assert {f.name for f in ref.frames} <= {f.name for f in model.frames}


def test_urdf_11_capsules(tmp_path):
    """capsule="capsule" writes one URDF 1.1 <capsule> per segment, its length |b - a| and its
    radius the segment's, centred between the end points in the host link's coordinates."""
    robot = wbc.robots.load("justin")
    out = export.urdf_text(robot, capsule="capsule")
    root = ET.fromstring(out.text)
    caps = {c.get("name"): c for link in root.findall("link") for c in link.findall("collision")}
    assert set(caps) == set(robot.skeleton.names)
    assert root.get("version") == "1.1"  # urdfdom 5.1 reads <capsule> in a URDF 1.1 only
    for s in robot.skeleton.segments:
        el = caps[s.name].find("geometry/capsule")
        assert float(el.get("radius")) == s.radius
        assert float(el.get("length")) == pytest.approx(s.length, abs=1e-12)
        host, placement = export.host_link(robot.model, s.frame)
        a, b = placement.act(np.array(s.a, float)), placement.act(np.array(s.b, float))
        origin = caps[s.name].find("origin")
        np.testing.assert_allclose([float(x) for x in origin.get("xyz").split()], 0.5 * (a + b), atol=1e-12)
        z = pin.rpy.rpyToMatrix(np.array([float(x) for x in origin.get("rpy").split()]))[:, 2]
        np.testing.assert_allclose(z, (b - a) / np.linalg.norm(b - a), atol=1e-12)  # the axis along b - a
    with pytest.raises(ValueError, match="capsule must be one of"):
        export.urdf_text(robot, capsule="mesh")
    (tmp_path / "j.urdf").write_text(out.text)
    with pytest.raises(ValueError, match="URDF 1.1 .* export with capsule='cylinder'"):
        export.load(robot, tmp_path / "j.urdf")


@pytest.mark.skipif(example_robot_data() is None, reason="example-robot-data is not installed")
@pytest.mark.parametrize("relative_to", ["urdf folder", "package root"])
def test_relative_mesh_paths_still_point_at_the_meshes(relative_to, tmp_path):
    """A URDF naming its meshes by relative paths (relative to its own folder, or to an ancestor
    folder, which pinocchio searches as a package folder), exported to another folder: every mesh
    path names an existing file and pinocchio loads as many visual shapes as from the source."""
    erd = example_robot_data() / "z1_description"
    pkg = tmp_path / "pkg"
    (pkg / "urdf").mkdir(parents=True)
    (pkg / "meshes").symlink_to(erd / "meshes")
    prefix = "../" if relative_to == "urdf folder" else ""
    text = (erd / "urdf" / "z1.urdf").read_text().replace("package://example-robot-data/robots/z1_description/",
                                                          prefix)
    (pkg / "urdf" / "z1.urdf").write_text(text)
    gen = skeleton_from_urdf(pkg / "urdf" / "z1.urdf", samples=50)
    out = tmp_path / "elsewhere" / "deeper" / "z1.urdf"
    gen.export(urdf=out)
    meshes = [m.get("filename") for m in ET.parse(out).getroot().iter("mesh")]
    assert meshes and all((out.parent / m).resolve().is_file() for m in meshes)
    visual = geometry(pin.buildModelFromUrdf(str(out)), out, "visual", [])
    assert visual.ngeoms == gen.robot.geometry("visual").ngeoms > 0


@pytest.mark.parametrize("name", wbc.robots.available())
def test_pink_runs_its_self_collision_barrier_on_the_exported_files(name, tmp_path):
    """pink's SelfCollisionBarrier, on a Configuration built from the exported URDF and SRDF: its
    distances are our clearances (the closest pair's to 1e-9 m), and pink's IK with the barrier
    returns finite velocities, step by step: on the dual Panda towards a left TCP target across the
    other arm, on the others towards a posture."""
    import pink
    from pink.barriers import SelfCollisionBarrier
    from pink.tasks import FrameTask, PostureTask

    robot = wbc.robots.load(name)
    model, gm, _, _ = exported(robot, tmp_path)
    data, gd = model.createData(), pin.GeometryData(gm)
    for request in gd.distanceRequests:
        request.gjk_tolerance = GJK_TOLERANCE
    q = robot.full(robot.neutral())
    config = pink.Configuration(model, data, q, collision_model=gm, collision_data=gd)
    barrier = SelfCollisionBarrier(n_collision_pairs=len(gm.collisionPairs), d_min=0.005)
    state = wbc.State(robot)
    state.update(robot.neutral(), np.zeros(robot.nv))
    assert barrier.compute_barrier(config).min() + 0.005 == pytest.approx(state.evaluator.clearances().min(), abs=1e-9)
    if name == "dual_panda":
        tcp = robot.arms["left"].tcp
        task = FrameTask(tcp, position_cost=1.0, orientation_cost=0.0)
        target = config.get_transform_frame_to_world(tcp).copy()
        target.translation[1] -= 0.4  # across to the other arm
        task.set_target(target)
    else:
        task = PostureTask(cost=1.0)
        task.set_target(robot.full(robot.random_configuration(np.random.default_rng(2))))
    for _ in range(5 if name != "dual_panda" else 20):
        v = pink.solve_ik(config, [task], 0.01, solver="daqp", barriers=[barrier], safety_break=False)
        assert np.all(np.isfinite(v))
        config.integrate_inplace(v, 0.01)


@pytest.mark.parametrize("name", wbc.robots.available())
def test_placo_loads_the_exported_urdf_with_its_collisions(name, tmp_path, monkeypatch):
    """placo's RobotWrapper on the exported URDF, its collision pairs from the --placo JSON beside
    it as collisions.json: the skeleton's pairs as geometry pairs (3 x 3 per pair of capsules), and
    placo's distances at the neutral posture are our clearances (to placo's GJK tolerance)."""
    import placo

    robot = wbc.robots.load(name)
    monkeypatch.setenv("ROS_PACKAGE_PATH", os.pathsep.join(str(d) for d in robot.source.package_dirs))
    urdf = tmp_path / "robot.urdf"
    export.write(robot, explain(robot, samples=SAMPLES), urdf=urdf, placo=tmp_path / "collisions.json")
    assert len(json.loads((tmp_path / "collisions.json").read_text())) == len(robot.skeleton.pairs)
    wrapper = placo.RobotWrapper(str(urdf))
    parts = {s.name: 1 if s.length == 0.0 else 3 for s in robot.skeleton.segments}
    assert len(wrapper.collision_model.collisionPairs) == sum(parts[p.a] * parts[p.b] for p in robot.skeleton.pairs)
    q = robot.full(robot.neutral())
    for j in range(1, robot.model.njoints):
        if robot.model.joints[j].nq == 1:
            wrapper.set_joint(robot.model.names[j], float(q[robot.model.joints[j].idx_q]))
    wrapper.update_kinematics()
    placo_min = min(d.min_distance for d in wrapper.distances())
    state = wbc.State(robot)
    state.update(robot.neutral(), np.zeros(robot.nv))
    assert placo_min == pytest.approx(state.evaluator.clearances().min(), abs=1e-6)


def test_read_srdf_refuses_what_it_cannot_use(tmp_path):
    robot = wbc.robots.load("justin")
    bad = tmp_path / "bad.srdf"
    with pytest.raises(ValueError, match="no such file"):
        export.read_srdf(tmp_path / "none.srdf")
    bad.write_text("<robot><disable_collisions link1='a'/></robot>")
    with pytest.raises(ValueError, match="needs link1 and link2"):
        export.read_srdf(bad)
    bad.write_text("<robot><disable_collisions link1='a' link2='b'/>")
    with pytest.raises(ValueError, match="not XML"):
        export.read_srdf(bad)
    bad.write_text("<srdf/>")
    with pytest.raises(ValueError, match="root element must be <robot>"):
        export.read_srdf(bad)
    link = next(f.name for f in robot.model.frames if f.type == pin.FrameType.BODY and f.name != "universe")
    bad.write_text(f"<robot><disable_collisions link1='nose' link2='{link}' reason='Never'/></robot>")
    with pytest.raises(ValueError, match=r"links \['nose'\] are not links of the URDF"):
        export.read_srdf(bad, robot.model)
    with pytest.raises(ValueError, match="srdf must be a file name ending in .srdf"):
        export.write(robot, [], srdf=tmp_path / "x.xml")


needs_erd = pytest.mark.skipif(example_robot_data() is None, reason="example-robot-data is not installed")


@needs_erd
def test_an_imported_srdf_is_respected_and_a_written_one_reads_back(tmp_path):
    """A skeleton generated from the Z1's URDF, its SRDF written for that URDF, then generated again
    from that SRDF: the same pairs, every non-adjacent exclusion now from the SRDF (with its reason)
    and recorded so in robot.toml. An SRDF that also disables a pair the sampling keeps removes it."""
    urdf = example_robot_data() / "z1_description" / "urdf" / "z1.urdf"
    first = skeleton_from_urdf(urdf, samples=200)
    srdf = tmp_path / "z1.srdf"
    export.write(first.robot, first.exclusions, srdf=srdf)
    again = skeleton_from_urdf(urdf, samples=200, srdf=srdf)
    assert sorted(map(sorted, again.pairs)) == sorted(map(sorted, first.pairs))
    imported = [e for e in again.exclusions if e.reason != "adjacent"]
    assert imported and all(e.reason == "srdf" and e.srdf_reason.endswith("in z1.srdf") for e in imported)
    assert {e.srdf_reason.split(" in ")[0] for e in imported} <= set(export.MOVEIT_REASONS.values())
    toml = again.toml(tmp_path / "robot.toml")
    assert "reason srdf: from z1.srdf" in toml and "# srdf: disabled by the SRDF (" in toml
    a, b = first.pairs[0]
    spans = export.segment_links(first.robot)
    extra = "".join(f'<disable_collisions link1="{la}" link2="{lb}" reason="User"/>' for la in spans[a]
                    for lb in spans[b])
    srdf.write_text(srdf.read_text().replace("</robot>", extra + "</robot>"))
    fewer = skeleton_from_urdf(urdf, samples=200, srdf=srdf)
    assert sorted(map(sorted, fewer.pairs)) == sorted(sorted(p) for p in first.pairs if set(p) != {a, b})
    assert next(e for e in fewer.exclusions if {e.a, e.b} == {a, b}).srdf_reason == \
        "User in z1.srdf; the sampled rules keep it"
    assert "note: 1 pair the SRDF disables is kept by the sampled rules" in fewer.report()
    assert "note:" not in again.report()


@needs_erd
def test_the_command_line_exports_and_imports(tmp_path, capsys):
    """``wbc skeleton URDF --from-srdf IN -o robot.toml --srdf OUT --urdf OUT --placo OUT`` on the
    UR5 with example-robot-data's own SRDF: every file written, the SRDF's disabled pair excluded;
    a shipped robot exports too; the errors name the option."""
    share = example_robot_data() / "ur_description"
    out = tmp_path / "ur5"
    assert main(["skeleton", str(share / "urdf" / "ur5_robot.urdf"), "--samples", "200", "--from-srdf",
                 str(share / "srdf" / "ur5.srdf"), "-o", str(out / "robot.toml"), "--srdf", str(out / "ur5.srdf"),
                 "--urdf", str(out / "ur5.urdf"), "--placo", str(out / "collisions.json")]) == 0
    printed = capsys.readouterr().out
    assert re.search(r"[1-9]\d* srdf", printed) and f"wrote {out / 'ur5.srdf'}" in printed
    assert export.load(wbc.robots.load_spec(out / "robot.toml"), out / "ur5.urdf", out / "ur5.srdf")[1].ngeoms
    assert main(["skeleton", str(out / "ur5.urdf"), "--urdf", str(out / "ur5.urdf")]) == 2
    assert "--urdf" in capsys.readouterr().err and "would be overwritten"
    assert main(["skeleton", "justin", "--capsule", "capsule", "--srdf", str(tmp_path / "j.srdf")]) == 2
    assert "give --urdf FILE too" in capsys.readouterr().err
    assert main(["skeleton", str(share / "urdf" / "ur5_robot.urdf"), "--from-srdf",
                 str(share / "urdf" / "ur5_robot.urdf")]) == 2
    assert "is a URDF (it defines links and joints), not an SRDF" in capsys.readouterr().err
    robot = wbc.robots.load_spec(out / "robot.toml")
    assert frozenset(("forearm_link", "wrist_2_link")) not in {frozenset((p.a, p.b)) for p in robot.skeleton.pairs}
    assert frozenset(("forearm_link", "wrist_2_link")) in export.read_srdf(out / "ur5.srdf")
    assert len(json.loads((out / "collisions.json").read_text())) == len(robot.skeleton.pairs)
    assert main(["skeleton", "justin", "--samples", "50", "--srdf", str(tmp_path / "j.srdf")]) == 0
    assert f"wrote {tmp_path / 'j.srdf'}" in capsys.readouterr().out
    assert export.read_srdf(tmp_path / "j.srdf", wbc.robots.load("justin").model)
    assert main(["skeleton", "justin", "--srdf", str(tmp_path / "j.xml")]) == 2
    assert "--srdf must be a file name ending in .srdf" in capsys.readouterr().err
    assert main(["skeleton", "justin", "--from-srdf", str(out / "ur5.srdf")]) == 2
    assert "--from-srdf needs a URDF" in capsys.readouterr().err


@needs_erd
def test_an_srdf_names_only_links_with_shapes(tmp_path):
    """The UR5's base segment is on its shapeless world link, fixed to base_link: an SRDF that
    disables base_link / forearm_link (MoveIt names only links with collision geometry) excludes
    that segment pair."""
    urdf = example_robot_data() / "ur_description" / "urdf" / "ur5_robot.urdf"
    first = skeleton_from_urdf(urdf, samples=100)
    spans = export.segment_links(first.robot)
    base = next(s for s, links in spans.items() if "base_link" in links)
    assert "world" not in spans[base]
    pair = next(p for p in first.pairs if base in p and "forearm_link" in p)
    srdf = tmp_path / "ur5.srdf"
    srdf.write_text('<robot name="ur5"><disable_collisions link1="base_link" link2="forearm_link" reason="Never"/>'
                    "</robot>")
    again = skeleton_from_urdf(urdf, samples=100, srdf=srdf)
    assert set(pair) not in [set(p) for p in again.pairs]
    assert next(e for e in again.exclusions if {e.a, e.b} == set(pair)).reason == "srdf"


def test_links_a_spec_locks_together_are_left_to_moveit(tmp_path):
    """G1's spec locks its legs into the pelvis's body, so the skeleton has one capsule over them;
    the SRDF for G1's own URDF disables as fixed together only links the URDF itself fixes, never a
    knee against the other knee."""
    robot = wbc.robots.load("g1")
    srdf = tmp_path / "g1.srdf"
    export.write(robot, explain(robot, samples=SAMPLES), srdf=srdf)
    src = robot.source
    full = wbc.model.urdf.build(wbc.model.urdf.UrdfSource(src.path, src.package_dirs, {}, src.base))[0]
    body = {f.name: f.parentJoint for f in full.frames if f.type == pin.FrameType.BODY}
    fixed = [(e.get("link1"), e.get("link2")) for e in ET.parse(srdf).getroot().iter("disable_collisions")
             if e.get("reason") == "Adjacent" and body[e.get("link1")] == body[e.get("link2")]]
    adjacent = [(e.get("link1"), e.get("link2")) for e in ET.parse(srdf).getroot().iter("disable_collisions")
                if e.get("reason") == "Adjacent"]
    assert fixed and not any("knee" in a and "knee" in b for a, b in adjacent)
    for a, b in adjacent:  # every other Adjacent is a pair of chain neighbours of the skeleton
        assert body[a] == body[b] or full.parents[body[a]] == body[b] or full.parents[body[b]] == body[a] or \
            robot.model.existBodyName(a)


@needs_erd
def test_an_srdf_started_from_stays_disabled_in_the_one_written(tmp_path):
    """Generated from the Panda's URDF and its MoveIt SRDF, the SRDF written for the Panda's own URDF
    disables every pair the input disabled (the capsule of link7 spans the hand and the fingers, so
    the skeleton checks some of them at segment level: they keep the input's reason)."""
    erd = example_robot_data() / "panda_description"
    given = erd / "srdf" / "panda.srdf"
    gen = skeleton_from_urdf(erd / "urdf" / "panda.urdf", lock={"panda_finger_joint*": 0.0}, samples=100,
                             srdf=given)
    out = tmp_path / "panda.srdf"
    gen.export(srdf=out)
    before, after = export.read_srdf(given), export.read_srdf(out)
    assert before.keys() <= after.keys()
    assert "as the SRDF it started from had it" in out.read_text()


def test_names_are_escaped_in_the_srdf_and_the_urdf(tmp_path):
    """A robot named 'R&D --v2-' whose segment is on a link named 'arm&hand': the SRDF and the URDF
    are XML and name them exactly; no comment holds '--'."""
    here = wbc.robots.HERE / "justin"
    (tmp_path / "j.urdf").write_text((here / "justin.urdf").read_text().replace('"left_arm_link4"',
                                                                                 '"arm&amp;hand"'))
    spec = (here / "robot.toml").read_text().replace('urdf = "justin.urdf"', 'urdf = "j.urdf"')
    spec = spec.replace('frame = "left_arm_link4"', 'frame = "arm&hand"').replace('name = "justin"',
                                                                                 'name = "R&D --v2-"')
    (tmp_path / "robot.toml").write_text(spec)
    robot = wbc.robots.load_spec(tmp_path / "robot.toml")
    export.write(robot, explain(robot, samples=20), urdf=tmp_path / "out.urdf", srdf=tmp_path / "out.srdf")
    for name in ("out.urdf", "out.srdf"):
        text = (tmp_path / name).read_text()
        root = ET.fromstring(text)
        assert root.get("name") == ("R&D --v2-" if name.endswith("srdf") else "justin")  # the URDF's own name
        assert "arm&hand" in {e.get("name") for e in root.iter("link")} | {
            e.get(k) for e in root.iter("disable_collisions") for k in ("link1", "link2")}
        for comment in re.findall(r"<!--(.*?)-->", text, re.S):
            assert "--" not in comment and not comment.endswith("-")


def test_an_export_never_overwrites_the_robots_urdf(tmp_path):
    robot = wbc.robots.load("justin")
    with pytest.raises(ValueError, match="is the robot's own URDF"):
        export.write(robot, [], urdf=robot.source.path)
    with pytest.raises(ValueError, match="must be different files"):
        export.write(robot, [], urdf=tmp_path / "a.srdf", srdf=tmp_path / "a.srdf")


@pytest.mark.parametrize("name", ["talos", "pr2"])
def test_the_urdfs_banner_and_namespaces_are_kept(name):
    """The comments before the root element (xacro's banner) and the namespace prefixes (PR2's
    controller:, interface:) are the source's."""
    robot = wbc.robots.load(name)
    text, source = export.urdf_text(robot).text, robot.source.path.read_text()
    before = [re.findall(r"<!--.*?-->", t.split("<robot", 1)[0], re.S) for t in (source, text)]
    assert before[0] and before[1][:len(before[0])] == before[0]
    prefixes = {p for p in re.findall(r"<(\w+):", source)}
    assert {p for p in re.findall(r"<(\w+):", text)} == prefixes and "ns0" not in prefixes
