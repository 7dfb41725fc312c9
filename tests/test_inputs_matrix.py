"""Bad inputs of wbc.model.matrix: sampled pairs, clearances and the collision matrix.

Every bad input named; the rows' rules and helpers: tests/inputs.py."""

from __future__ import annotations

import numpy as np
import pytest
from inputs import INF, NAN, SE, Table, check_row, seg

from wbc.model.matrix import collision_matrix, pair_clearance, sample_pairs

rows = Table()


# ---------------------------------------------------------------- wbc.model.matrix and wbc.model.neutral

def sampled_with(c, clearance):
    """The sampled pairs of the two-arm robot with other clearances."""
    return type(c.sampled)(c.sampled.names, clearance, c.sampled.adjacent)


rows("sample_pairs",
     ("robot None", lambda c: sample_pairs(None, c.segs, 20), ValueError, r"robot must be a wbc\.Robot, got None"),
     ("robot a pinocchio Model", lambda c: sample_pairs(c.two.model, c.segs, 20), ValueError,
      r"robot must be a wbc\.Robot"),
     ("segments empty", lambda c: sample_pairs(c.two, [], 20), SE, r"skeleton has no segments"),
     ("segments 5", lambda c: sample_pairs(c.two, 5, 20), SE, r"segments must be a list of wbc\.Segment"),
     ("segments one Segment", lambda c: sample_pairs(c.two, c.segs[0], 20), SE,
      r"segments must be a list of wbc\.Segment"),
     ("segments of tuples", lambda c: sample_pairs(c.two, [("body", "body", (0, 0, 0), (0, 0, 0.5), 0.1)], 20), SE,
      r"segments\[0\] must be a wbc\.Segment"),
     ("segment frame unknown", lambda c: sample_pairs(c.two, [*c.segs, seg(4, name="x", frame="hand")], 20), SE,
      r"segment 5 \('x'\): unknown frame 'hand'"),
     ("segments of another robot", lambda c: sample_pairs(c.two, list(c.justin.skeleton.segments), 20), SE,
      r"segment 0 \('abdomen'\): unknown frame 'torso_3_link'"),
     ("samples 0", lambda c: sample_pairs(c.two, c.segs, 0), ValueError, r"samples must be an integer >= 1, got 0"),
     ("samples -1", lambda c: sample_pairs(c.two, c.segs, -1), ValueError, r"samples must be an integer >= 1"),
     ("samples 1.5", lambda c: sample_pairs(c.two, c.segs, 1.5), ValueError, r"samples must be an integer >= 1"),
     ("samples '20'", lambda c: sample_pairs(c.two, c.segs, "20"), ValueError, r"samples must be an integer >= 1"),
     ("samples True", lambda c: sample_pairs(c.two, c.segs, True), ValueError, r"samples must be an integer >= 1"),
     ("samples NaN", lambda c: sample_pairs(c.two, c.segs, NAN), ValueError, r"samples must be an integer >= 1"),
     ("samples inf", lambda c: sample_pairs(c.two, c.segs, INF), ValueError, r"samples must be an integer >= 1"),
     ("seed -1", lambda c: sample_pairs(c.two, c.segs, 20, -1), ValueError, r"seed must be an integer >= 0, got -1"),
     ("seed 1.5", lambda c: sample_pairs(c.two, c.segs, 20, 1.5), ValueError, r"seed must be an integer >= 0"),
     ("seed '0'", lambda c: sample_pairs(c.two, c.segs, 20, "0"), ValueError, r"seed must be an integer >= 0"),
     ("seed True", lambda c: sample_pairs(c.two, c.segs, 20, True), ValueError, r"seed must be an integer >= 0"),
     ("seed None", lambda c: sample_pairs(c.two, c.segs, 20, None), ValueError, r"seed must be an integer >= 0"),
     ("seed a Generator", lambda c: sample_pairs(c.two, c.segs, 20, np.random.default_rng(0)), ValueError,
      r"seed must be an integer >= 0"),
     )

rows("pair_clearance",
     ("robot None", lambda c: pair_clearance(None, c.segs, c.sampled.names, c.two.neutral()), ValueError,
      r"robot must be a wbc\.Robot"),
     ("segments empty", lambda c: pair_clearance(c.two, [], c.sampled.names, c.two.neutral()), SE,
      r"skeleton has no segments"),
     ("segments 5", lambda c: pair_clearance(c.two, 5, c.sampled.names, c.two.neutral()), SE,
      r"segments must be a list of wbc\.Segment"),
     ("names unknown segment", lambda c: pair_clearance(c.two, c.segs, [("body", "ghost")], c.two.neutral()),
      ValueError, r"unknown segment 'ghost'"),
     ("names of numbers", lambda c: pair_clearance(c.two, c.segs, [(1, 2)], c.two.neutral()), ValueError,
      r"names.*segment names"),
     ("names of three", lambda c: pair_clearance(c.two, c.segs, [("body", "l_fore", "r_fore")], c.two.neutral()),
      ValueError, r"names\[0\].*two segment names"),
     ("names a string", lambda c: pair_clearance(c.two, c.segs, "body", c.two.neutral()), ValueError,
      r"names must be a list of pairs"),
     ("names 5", lambda c: pair_clearance(c.two, c.segs, 5, c.two.neutral()), ValueError,
      r"names must be a list of pairs"),
     ("names a segment with itself", lambda c: pair_clearance(c.two, c.segs, [("body", "body")], c.two.neutral()),
      ValueError, r"itself"),
     ("q short", lambda c: pair_clearance(c.two, c.segs, c.sampled.names, np.zeros(3)), ValueError,
      r"q must have shape \(4,\)"),
     ("q NaN", lambda c: pair_clearance(c.two, c.segs, c.sampled.names, np.full(4, NAN)), ValueError,
      r"q must be finite"),
     ("q inf", lambda c: pair_clearance(c.two, c.segs, c.sampled.names, np.full(4, INF)), ValueError,
      r"q must be finite"),
     ("q strings", lambda c: pair_clearance(c.two, c.segs, c.sampled.names, ["0"] * 4), ValueError,
      r"q must be an array of 4 numbers"),
     ("q None", lambda c: pair_clearance(c.two, c.segs, c.sampled.names, None), ValueError,
      r"q must have shape \(4,\)"),
     ("q 2-D", lambda c: pair_clearance(c.two, c.segs, c.sampled.names, np.zeros((1, 4))), ValueError,
      r"q must have shape \(4,\)"),
     )

rows("collision_matrix",
     ("sampled None", lambda c: collision_matrix(None, c.at_neutral, 0.1), ValueError, r"sampled must be"),
     ("sampled the clearance array", lambda c: collision_matrix(c.sampled.clearance, c.at_neutral, 0.1), ValueError,
      r"sampled must be"),
     ("neutral short", lambda c: collision_matrix(c.sampled, c.at_neutral[:2], 0.1), ValueError,
      r"neutral must be one clearance per sampled pair \(6,\), got \(2,\)"),
     ("neutral 2-D", lambda c: collision_matrix(c.sampled, c.at_neutral[None], 0.1), ValueError,
      r"neutral must be one clearance per sampled pair \(6,\), got \(1, 6\)"),
     ("neutral a number", lambda c: collision_matrix(c.sampled, 0.1, 0.1), ValueError,
      r"neutral must be one clearance per sampled pair \(6,\), got \(\)"),
     ("neutral None", lambda c: collision_matrix(c.sampled, None, 0.1), ValueError,
      r"neutral must be one clearance per sampled pair"),
     ("neutral NaN", lambda c: collision_matrix(c.sampled, np.full(6, NAN), 0.1), ValueError,
      r"neutral must be finite"),
     ("neutral strings", lambda c: collision_matrix(c.sampled, ["a"] * 6, 0.1), ValueError, r"neutral must be"),
     ("neutral bools", lambda c: collision_matrix(c.sampled, np.ones(6, dtype=bool), 0.1), ValueError,
      r"neutral must be"),
     ("sampled clearance NaN",
      lambda c: collision_matrix(sampled_with(c, np.full_like(c.sampled.clearance, NAN)), c.at_neutral, 0.1),
      ValueError, r"sampled\.clearance must be finite"),
     ("d_start 0", lambda c: collision_matrix(c.sampled, c.at_neutral, 0.0), ValueError,
      r"d_start must be finite and > 0, got 0\.0"),
     ("d_start -1", lambda c: collision_matrix(c.sampled, c.at_neutral, -1.0), ValueError,
      r"d_start must be finite and > 0"),
     ("d_start NaN", lambda c: collision_matrix(c.sampled, c.at_neutral, NAN), ValueError,
      r"d_start must be finite and > 0"),
     ("d_start inf", lambda c: collision_matrix(c.sampled, c.at_neutral, INF), ValueError,
      r"d_start must be finite and > 0"),
     ("d_start a string", lambda c: collision_matrix(c.sampled, c.at_neutral, "0.1"), ValueError,
      r"d_start must be a number > 0"),
     ("d_start True", lambda c: collision_matrix(c.sampled, c.at_neutral, True), ValueError,
      r"d_start must be a number > 0"),
     ("d_start None", lambda c: collision_matrix(c.sampled, c.at_neutral, None), ValueError,
      r"d_start must be finite and > 0"),
     ("always 0", lambda c: collision_matrix(c.sampled, c.at_neutral, 0.1, 0.0), ValueError,
      r"always must be finite and > 0"),
     ("always 1.5", lambda c: collision_matrix(c.sampled, c.at_neutral, 0.1, 1.5), ValueError,
      r"always must be a fraction in \(0, 1\], got 1\.5"),
     ("always 95 (a percentage)", lambda c: collision_matrix(c.sampled, c.at_neutral, 0.1, 95), ValueError,
      r"always must be a fraction in \(0, 1\]"),
     ("always NaN", lambda c: collision_matrix(c.sampled, c.at_neutral, 0.1, NAN), ValueError,
      r"always must be finite and > 0"),
     ("always a string", lambda c: collision_matrix(c.sampled, c.at_neutral, 0.1, "0.95"), ValueError,
      r"always must be a number > 0"),
     ("always True", lambda c: collision_matrix(c.sampled, c.at_neutral, 0.1, True), ValueError,
      r"always must be a number > 0"),
     )


@pytest.mark.parametrize("call, error, match", rows.params)
def test_bad_input(request, row_objects, call, error, match):
    check_row(request, row_objects, call, error, match)
