"""Bad inputs of wbc.viz.

Every bad input named; the rows' rules and helpers: tests/inputs.py."""

from __future__ import annotations

import numpy as np
import pytest
from inputs import INF, NAN, Table, check_row

from wbc import viz

rows = Table()


# ---------------------------------------------------------------- viz

rows("viz",
     ("clearance_level d_start a string", lambda c: viz.clearance_level(0.1, "0.3"), ValueError, r"d_start"),
     ("SceneBuilder d_start a string", lambda c: viz.SceneBuilder(c.two, d_start="x"), ValueError, r"d_start"),
     ("replay_html fps 0", lambda c: viz.replay_html(c.log, c.two, fps=0.0), ValueError, r"fps"),
     ("replay_html fps NaN", lambda c: viz.replay_html(c.log, c.two, fps=NAN), ValueError, r"fps"),
     ("snapshot_html tick out of range", lambda c: viz.snapshot_html(c.log, c.two, 99), ValueError, r"\bi\b"),
     ("replay_html robot None", lambda c: viz.replay_html(c.log, None), ValueError, r"robot"),
     )


# ---------------------------------------------------------------- arm_stack, arm_push, resistible_force, preview_html

rows("preview_html",
     ("robot None", lambda c: viz.preview_html(None), ValueError, r"robot must be a wbc\.Robot, got None"),
     ("robot a pinocchio Model", lambda c: viz.preview_html(c.two.model), ValueError, r"robot must be a wbc\.Robot"),
     ("q short", lambda c: viz.preview_html(c.two, np.zeros(3)), ValueError,
      r"q must have shape \(4,\) for robot 'two_arm', got \(3,\)"),
     ("q NaN", lambda c: viz.preview_html(c.two, np.full(4, NAN)), ValueError, r"q must be finite"),
     ("q inf", lambda c: viz.preview_html(c.two, np.full(4, INF)), ValueError, r"q must be finite"),
     ("q strings", lambda c: viz.preview_html(c.two, ["0"] * 4), ValueError, r"q must be an array of 4 numbers"),
     ("q bools", lambda c: viz.preview_html(c.two, [True] * 4), ValueError, r"q must be an array of 4 numbers"),
     ("q 2-D", lambda c: viz.preview_html(c.two, np.zeros((1, 4))), ValueError, r"q must have shape \(4,\)"),
     ("d_start 0", lambda c: viz.preview_html(c.two, None, None, 0.0), ValueError, r"d_start must be finite and > 0"),
     ("d_start -1", lambda c: viz.preview_html(c.two, None, None, -1.0), ValueError, r"d_start must be finite and > 0"),
     ("d_start NaN", lambda c: viz.preview_html(c.two, None, None, NAN), ValueError, r"d_start must be finite and > 0"),
     ("d_start inf", lambda c: viz.preview_html(c.two, None, None, INF), ValueError, r"d_start must be finite and > 0"),
     ("d_start a string", lambda c: viz.preview_html(c.two, None, None, "0.3"), ValueError,
      r"d_start must be a number > 0"),
     ("d_start True", lambda c: viz.preview_html(c.two, None, None, True), ValueError, r"d_start must be a number > 0"),
     ("path a folder", lambda c: viz.preview_html(c.two, None, c.tmp), ValueError, r"path"),
     ("path in a missing folder", lambda c: viz.preview_html(c.two, None, c.tmp / "nowhere" / "page.html"), ValueError,
      r"path"),
     ("path 5", lambda c: viz.preview_html(c.two, None, 5), ValueError, r"path must be"),
     )


@pytest.mark.parametrize("call, error, match", rows.params)
def test_bad_input(request, row_objects, call, error, match):
    check_row(request, row_objects, call, error, match)
