"""Bad inputs of wbc.model.neutral: find_neutral.

Every bad input named; the rows' rules and helpers: tests/inputs.py."""

from __future__ import annotations

import pytest
from inputs import INF, NAN, SE, Table, check_row, seg

from wbc.model.neutral import find_neutral

rows = Table()


# ---------------------------------------------------------------- wbc.model.matrix and wbc.model.neutral

def neutral_of(c, **kw):
    """find_neutral on the two-arm robot, its segments, the pair of forearms, 5 steps, with arguments changed."""
    return find_neutral(c.two, **({"segments": c.segs, "pairs": [("l_fore", "r_fore")], "iterations": 5} | kw))


rows("find_neutral",
     ("robot None", lambda c: find_neutral(None), ValueError, r"robot must be a wbc\.Robot, got None"),
     ("robot a pinocchio Model", lambda c: find_neutral(c.two.model), ValueError, r"robot must be a wbc\.Robot"),
     ("segments 5", lambda c: neutral_of(c, segments=5), SE, r"segments must be a list of wbc\.Segment"),
     ("segments one Segment", lambda c: neutral_of(c, segments=c.segs[0]), SE,
      r"segments must be a list of wbc\.Segment"),
     ("segment frame unknown", lambda c: neutral_of(c, segments=[seg(0, frame="hand")], pairs=[]), SE,
      r"segment 0 \('body'\): unknown frame 'hand'"),
     ("pairs without segments", lambda c: neutral_of(c, segments=[]), ValueError, r"pairs"),
     ("pairs unknown segment", lambda c: neutral_of(c, pairs=[("l_fore", "ghost")]), SE,
      r"pair 0 \('l_fore', 'ghost'\): unknown segment 'ghost'"),
     ("pairs chain neighbours", lambda c: neutral_of(c, pairs=[("l_fore", "l_upper")]), SE,
      r"pair 0 \('l_fore', 'l_upper'\): chain neighbours"),
     ("pairs a string", lambda c: neutral_of(c, pairs="l_fore"), SE, r"pairs must be a list of pairs"),
     ("pairs 5", lambda c: neutral_of(c, pairs=5), SE, r"pairs must be a list of pairs"),
     ("pairs of three", lambda c: neutral_of(c, pairs=[("l_fore", "r_fore", "body")]), SE,
      r"pair 0: expected a Pair or two segment names"),
     ("targets a list", lambda c: neutral_of(c, targets=[0.3, 0.0, 1.0]), ValueError, r"targets must be a mapping"),
     ("targets a string", lambda c: neutral_of(c, targets="l_tcp"), ValueError, r"targets must be a mapping"),
     ("targets unknown frame", lambda c: neutral_of(c, targets={"hand": (0.3, 0.0, 1.0)}), ValueError,
      r"targets: unknown frames \['hand'\]; frames are \['universe', 'body', "),
     ("targets frame 5", lambda c: neutral_of(c, targets={5: (0.3, 0.0, 1.0)}), ValueError,
      r"targets: unknown frames \[5\]"),
     ("targets of two", lambda c: neutral_of(c, targets={"l_tcp": (0.3, 0.0)}), ValueError,
      r"targets\['l_tcp'\] \(m\) must be 3 finite numbers, got \(0\.3, 0\.0\)"),
     ("targets NaN", lambda c: neutral_of(c, targets={"l_tcp": (NAN, 0.0, 1.0)}), ValueError,
      r"targets\['l_tcp'\] \(m\) must be 3 finite numbers"),
     ("targets inf", lambda c: neutral_of(c, targets={"l_tcp": (0.3, INF, 1.0)}), ValueError,
      r"targets\['l_tcp'\] \(m\) must be 3 finite numbers"),
     ("targets strings", lambda c: neutral_of(c, targets={"l_tcp": ("0", "0", "1")}), ValueError,
      r"targets\['l_tcp'\] \(m\) must be 3 finite numbers"),
     ("targets bools", lambda c: neutral_of(c, targets={"l_tcp": (True, False, True)}), ValueError,
      r"targets\['l_tcp'\] \(m\) must be 3 finite numbers"),
     ("targets a number", lambda c: neutral_of(c, targets={"l_tcp": 1.0}), ValueError,
      r"targets\['l_tcp'\] \(m\) must be 3 finite numbers"),
     ("targets 2-D", lambda c: neutral_of(c, targets={"l_tcp": [[0.3, 0.0, 1.0]]}), ValueError,
      r"targets\['l_tcp'\] \(m\) must be 3 finite numbers"),
     ("margin -0.01", lambda c: neutral_of(c, margin=-0.01), ValueError, r"margin must be finite and >= 0"),
     ("margin NaN", lambda c: neutral_of(c, margin=NAN), ValueError, r"margin must be finite and >= 0"),
     ("margin inf", lambda c: neutral_of(c, margin=INF), ValueError, r"margin must be finite and >= 0"),
     ("margin a string", lambda c: neutral_of(c, margin="0.02"), ValueError, r"margin must be a number"),
     ("margin True", lambda c: neutral_of(c, margin=True), ValueError, r"margin must be a number"),
     ("margin of two", lambda c: neutral_of(c, margin=[0.02, 0.03]), ValueError, r"margin must be a single number"),
     ("limit_margin 0.5", lambda c: neutral_of(c, limit_margin=0.5), ValueError,
      r"limit_margin must be a fraction of the range in \[0, 0\.5\), got 0\.5"),
     ("limit_margin 1.5", lambda c: neutral_of(c, limit_margin=1.5), ValueError,
      r"limit_margin must be a fraction of the range in \[0, 0\.5\)"),
     ("limit_margin -0.1", lambda c: neutral_of(c, limit_margin=-0.1), ValueError,
      r"limit_margin must be finite and >= 0"),
     ("limit_margin NaN", lambda c: neutral_of(c, limit_margin=NAN), ValueError, r"limit_margin must be finite"),
     ("limit_margin a string", lambda c: neutral_of(c, limit_margin="0.05"), ValueError,
      r"limit_margin must be a number"),
     ("limit_margin True", lambda c: neutral_of(c, limit_margin=True), ValueError, r"limit_margin must be a number"),
     ("iterations -1", lambda c: neutral_of(c, iterations=-1), ValueError, r"iterations must be an integer >= 0"),
     ("iterations 1.5", lambda c: neutral_of(c, iterations=1.5), ValueError, r"iterations must be an integer >= 0"),
     ("iterations '5'", lambda c: neutral_of(c, iterations="5"), ValueError, r"iterations must be an integer >= 0"),
     ("iterations True", lambda c: neutral_of(c, iterations=True), ValueError, r"iterations must be an integer"),
     ("iterations NaN", lambda c: neutral_of(c, iterations=NAN), ValueError, r"iterations must be an integer"),
     ("iterations inf", lambda c: neutral_of(c, iterations=INF), ValueError, r"iterations must be an integer"),
     ("damping -1", lambda c: neutral_of(c, damping=-1.0), ValueError, r"damping must be finite and >= 0"),
     ("damping NaN", lambda c: neutral_of(c, damping=NAN), ValueError, r"damping must be finite and >= 0"),
     ("damping inf", lambda c: neutral_of(c, damping=INF), ValueError, r"damping must be finite and >= 0"),
     ("damping a string", lambda c: neutral_of(c, damping="0.05"), ValueError, r"damping must be a number"),
     ("damping True", lambda c: neutral_of(c, damping=True), ValueError, r"damping must be a number"),
     ("damping a list of one", lambda c: neutral_of(c, damping=[0.05]), ValueError, r"damping must be a single number"),
     ("damping 0 with fewer task rows than joints",
      lambda c: neutral_of(c, damping=0.0, pairs=[], targets={"l_tcp": (0.3, 0.0, 1.0)}), ValueError, r"damping"),
     )


@pytest.mark.parametrize("call, error, match", rows.params)
def test_bad_input(request, row_objects, call, error, match):
    check_row(request, row_objects, call, error, match)
