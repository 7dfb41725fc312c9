"""Skeleton spec validation (every error names its entry) and pair filtering."""

import numpy as np
import pytest
import wbc.robots

from wbc.model.skeleton import Segment, SkeletonError, build_skeleton


def seg(name="s", frame="left_arm_link4", a=(0, 0, 0), b=(0, 0, 0.39), radius=0.07, **kw):
    return Segment(name, frame, a, b, radius, **kw)


def test_unknown_frame_is_named(justin):
    with pytest.raises(SkeletonError, match=r"segment 0 \('s'\): unknown frame 'nowhere'"):
        build_skeleton(justin.model, [seg(frame="nowhere")])


@pytest.mark.parametrize("radius", [0.0, -0.1, float("nan")])
def test_radius_must_be_positive(justin, radius):
    with pytest.raises(SkeletonError, match=r"segment 0 \('s'\): radius must be > 0"):
        build_skeleton(justin.model, [seg(radius=radius)])


def test_zero_length_needs_allow_point(justin):
    with pytest.raises(SkeletonError, match=r"segment 1 \('p'\): zero-length segment"):
        build_skeleton(justin.model, [seg(), seg(name="p", b=(0, 0, 0))])
    sk = build_skeleton(justin.model, [seg(), seg(name="p", frame="torso_4_link", b=(0, 0, 0),
                                                      allow_point=True)])
    assert len(sk.segments) == 2


def test_duplicate_names(justin):
    with pytest.raises(SkeletonError, match=r"segment 1 \('s'\): duplicate segment name"):
        build_skeleton(justin.model, [seg(), seg(frame="torso_4_link")])


def test_bad_endpoint(justin):
    with pytest.raises(SkeletonError, match=r"segment 0 \('s'\) endpoint b: expected three finite numbers"):
        build_skeleton(justin.model, [seg(b=(0, 0))])


def test_pair_with_unknown_segment(justin):
    with pytest.raises(SkeletonError, match=r"pair 0 \('s', 'ghost'\): unknown segment 'ghost'"):
        build_skeleton(justin.model, [seg(), seg(name="t", frame="torso_4_link")], pairs=[("s", "ghost")])


def test_pair_with_itself(justin):
    with pytest.raises(SkeletonError, match=r"pair 0 \('s', 's'\): a segment cannot be paired with itself"):
        build_skeleton(justin.model, [seg(), seg(name="t", frame="torso_4_link")], pairs=[("s", "s")])


def test_exclusion_with_unknown_segment(justin):
    with pytest.raises(SkeletonError, match=r"excluded pair \('s', 'x'\): unknown segment 'x'"):
        build_skeleton(justin.model, [seg()], exclude=[("s", "x")])


def test_unknown_key_in_spec(tmp_path):
    urdf = wbc.robots.HERE / "justin" / "justin.urdf"
    spec = tmp_path / "robot.toml"
    spec.write_text(f'urdf = "{urdf}"\n[[segments]]\nname = "s"\nframe = "left_arm_link4"\n'
                    'a = [0, 0, 0]\nb = [0, 0, 0.3]\nradus = 0.1\n')
    msg = r"segments\[0\] \('s'\): unknown keys \['radus'\], missing keys \['radius'\]"
    with pytest.raises(SkeletonError, match=msg):
        wbc.robots.load_spec(spec)


def test_default_pairs_drop_chain_neighbours(justin):
    pairs = {frozenset((p.a, p.b)) for p in build_skeleton(justin.model, justin.skeleton.segments).pairs}
    neighbours = [("abdomen", "chest"), ("chest", "left_upper"), ("chest", "right_upper"),
                  ("left_upper", "left_fore"), ("left_fore", "left_hand"),
                  ("right_upper", "right_fore"), ("right_fore", "right_hand")]
    for a, b in neighbours:
        assert frozenset((a, b)) not in pairs
    assert len(pairs) == 8 * 7 // 2 - len(neighbours) == 21
    assert frozenset(("left_hand", "right_hand")) in pairs
    assert frozenset(("left_upper", "left_hand")) in pairs


def test_justin_spec_excludes_upper_arm_with_own_hand(justin):
    names = {frozenset((p.a, p.b)) for p in justin.skeleton.pairs}
    assert len(names) == 19
    assert frozenset(("left_upper", "left_hand")) not in names
    assert frozenset(("right_upper", "right_hand")) not in names


def test_exclusions_and_explicit_pairs(justin):
    segs = justin.skeleton.segments
    sk = build_skeleton(justin.model, segs, exclude=[("right_hand", "left_hand")])
    assert len(sk.pairs) == 20
    assert all({p.a, p.b} != {"left_hand", "right_hand"} for p in sk.pairs)
    sk = build_skeleton(justin.model, segs, pairs=[("left_hand", "right_hand"), ("left_fore", "right_fore")])
    assert [(p.a, p.b) for p in sk.pairs] == [("left_hand", "right_hand"), ("left_fore", "right_fore")]


def test_segments_on_one_body_are_neighbours(justin):
    sk = build_skeleton(justin.model, [seg(name="x"), seg(name="y", a=(0, 0.1, 0), b=(0, 0.1, 0.3)),
                                       seg(name="u", frame="left_arm_link2"), seg(name="z", frame="torso_4_link")])
    assert [(p.a, p.b) for p in sk.pairs] == [("x", "z"), ("y", "z")]


def test_pair_table_lists_every_pair(justin):
    text = justin.skeleton.table()
    assert len(text.splitlines()) == 1 + len(justin.skeleton.pairs)
    assert "left_hand" in text and "right_fore" in text


def test_pair_table_keeps_long_names_in_columns():
    """G1's link names run to 26 characters: every column starts at the same offset on every row."""
    from wbc.model.urdf import example_robot_data

    if example_robot_data() is None:
        pytest.skip("example-robot-data is not installed")
    sk = wbc.robots.load("g1").skeleton
    assert max(len(p.a) for p in sk.pairs) > 14
    d = np.linspace(0.1, 1.0, len(sk.pairs))
    rows = sk.table(d, d - 0.05).splitlines()
    second = rows[0].index("segment b")
    for row, p in zip(rows[1:], sk.pairs, strict=True):
        assert row[second - 2:second] == "  " and row[second:].startswith(p.b)
        assert len(row) == len(rows[1])  # the numbers end in one column
