"""Bad inputs of wbc.model.fit: capsule fitting.

Every bad input named; the rows' rules and helpers: tests/inputs.py."""

from __future__ import annotations

import coal
import numpy as np
import pytest
from inputs import INF, NAN, Table, check_row

from wbc.model.fit import Capsule, enclosed_fraction, enclosing_capsule, fit_capsules, geometry_points, hull_volume

rows = Table()


# ---------------------------------------------------------------- wbc.model.fit

rows("Capsule",
     ("a of two", lambda c: Capsule((0, 0), (0, 0, 1), 0.1), ValueError,
      r"Capsule a must be 3 finite numbers, got \(0, 0\)"),
     ("a NaN", lambda c: Capsule((NAN, 0, 0), (0, 0, 1), 0.1), ValueError, r"Capsule a must be 3 finite numbers"),
     ("a inf", lambda c: Capsule((0, INF, 0), (0, 0, 1), 0.1), ValueError, r"Capsule a must be 3 finite numbers"),
     ("a a string", lambda c: Capsule("abc", (0, 0, 1), 0.1), ValueError, r"Capsule a must be 3 finite numbers"),
     ("a None", lambda c: Capsule(None, (0, 0, 1), 0.1), ValueError, r"Capsule a must be 3 finite numbers"),
     ("a strings", lambda c: Capsule(("0", "0", "0"), (0, 0, 1), 0.1), ValueError,
      r"Capsule a must be 3 finite numbers"),
     ("a bools", lambda c: Capsule((True, False, False), (0, 0, 1), 0.1), ValueError,
      r"Capsule a must be 3 finite numbers"),
     ("b 2-D", lambda c: Capsule((0, 0, 0), [[0, 0, 1]], 0.1), ValueError, r"Capsule b must be 3 finite numbers"),
     ("b of four", lambda c: Capsule((0, 0, 0), (0, 0, 1, 0), 0.1), ValueError, r"Capsule b must be 3 finite"),
     ("radius -0.1", lambda c: Capsule((0, 0, 0), (0, 0, 1), -0.1), ValueError,
      r"Capsule radius must be finite and >= 0"),
     ("radius NaN", lambda c: Capsule((0, 0, 0), (0, 0, 1), NAN), ValueError, r"Capsule radius must be finite"),
     ("radius inf", lambda c: Capsule((0, 0, 0), (0, 0, 1), INF), ValueError, r"Capsule radius must be finite"),
     ("radius a string", lambda c: Capsule((0, 0, 0), (0, 0, 1), "0.1"), ValueError, r"Capsule radius must be a"),
     ("radius True", lambda c: Capsule((0, 0, 0), (0, 0, 1), True), ValueError, r"Capsule radius must be a"),
     ("radius a list", lambda c: Capsule((0, 0, 0), (0, 0, 1), [0.1]), ValueError,
      r"Capsule radius must be a single number"),
     ("radius None", lambda c: Capsule((0, 0, 0), (0, 0, 1), None), ValueError, r"Capsule radius must be"),
     )

POINTS_MSG = r"points must be a finite array of shape \(n, 3\), n >= 1"
for fn_name, fn in (("enclosing_capsule", lambda p: enclosing_capsule(p, 20)), ("hull_volume", hull_volume),
                    ("enclosed_fraction", lambda p: enclosed_fraction(p, Capsule((0, 0, 0), (0, 0, 1), 0.1)))):
    rows(fn_name,
         ("points empty", lambda c, f=fn: f(np.zeros((0, 3))), ValueError, POINTS_MSG + r", got shape \(0, 3\)"),
         ("points (n, 2)", lambda c, f=fn: f(np.zeros((5, 2))), ValueError, POINTS_MSG + r", got shape \(5, 2\)"),
         ("points one point (3,)", lambda c, f=fn: f([0.0, 0.0, 0.0]), ValueError, POINTS_MSG),
         ("points 3-D", lambda c, f=fn: f(np.zeros((2, 5, 3))), ValueError, POINTS_MSG),
         ("points NaN", lambda c, f=fn: f(np.full((5, 3), NAN)), ValueError, POINTS_MSG),
         ("points inf", lambda c, f=fn: f(np.array([[INF, 0.0, 0.0], [0.0, 0.0, 0.0]])), ValueError, POINTS_MSG),
         ("points a string", lambda c, f=fn: f("abc"), ValueError, POINTS_MSG),
         ("points None", lambda c, f=fn: f(None), ValueError, POINTS_MSG),
         ("points ragged", lambda c, f=fn: f([[0, 0, 0], [1, 1]]), ValueError, POINTS_MSG),
         ("points a dict", lambda c, f=fn: f({"a": 1}), ValueError, POINTS_MSG),
         ("points bools", lambda c, f=fn: f(np.ones((5, 3), dtype=bool)), ValueError, POINTS_MSG),
         ("points numeric strings", lambda c, f=fn: f([["0", "0", "0"], ["1", "0", "0"]]), ValueError, POINTS_MSG),
         )

rows("enclosing_capsule",
     ("directions 0", lambda c: enclosing_capsule(c.points, 0), ValueError, r"directions must be an integer >= 1"),
     ("directions -1", lambda c: enclosing_capsule(c.points, -1), ValueError, r"directions must be an integer >= 1"),
     ("directions 1.5", lambda c: enclosing_capsule(c.points, 1.5), ValueError, r"directions must be an integer"),
     ("directions '200'", lambda c: enclosing_capsule(c.points, "200"), ValueError, r"directions must be an integer"),
     ("directions True", lambda c: enclosing_capsule(c.points, True), ValueError, r"directions must be an integer"),
     ("directions NaN", lambda c: enclosing_capsule(c.points, NAN), ValueError, r"directions must be an integer"),
     )

rows("enclosed_fraction",
     ("capsule a tuple", lambda c: enclosed_fraction(c.points, ((0, 0, 0), (0, 0, 1), 0.1)), ValueError,
      r"capsule must be a wbc\.model\.fit\.Capsule, got \(\(0, 0, 0\)"),
     ("capsule None", lambda c: enclosed_fraction(c.points, None), ValueError, r"capsule must be a wbc\.model\.fit"),
     ("capsule a coal Capsule", lambda c: enclosed_fraction(c.points, coal.Capsule(0.1, 1.0)), ValueError,
      r"capsule must be a wbc\.model\.fit\.Capsule"),
     ("tol -1e-6", lambda c: enclosed_fraction(c.points, c.capsule, -1e-6), ValueError, r"tol must be finite and >= 0"),
     ("tol NaN", lambda c: enclosed_fraction(c.points, c.capsule, NAN), ValueError, r"tol must be finite and >= 0"),
     ("tol inf", lambda c: enclosed_fraction(c.points, c.capsule, INF), ValueError, r"tol must be finite and >= 0"),
     ("tol a string", lambda c: enclosed_fraction(c.points, c.capsule, "1e-6"), ValueError, r"tol must be a number"),
     ("tol True", lambda c: enclosed_fraction(c.points, c.capsule, True), ValueError, r"tol must be a number"),
     ("tol a list", lambda c: enclosed_fraction(c.points, c.capsule, [1e-6]), ValueError,
      r"tol must be a single number"),
     )

GEOM_MSG = r"geom must be a coal mesh \(BVHModel\*, Convex\) or a Box, Sphere, Ellipsoid, Capsule, Cylinder or Cone"
BOX = coal.Box(0.1, 0.2, 0.3)
rows("geometry_points",
     ("geom None", lambda c: geometry_points(None), ValueError, GEOM_MSG + r", got NoneType"),
     ("geom a string", lambda c: geometry_points("box"), ValueError, GEOM_MSG + r", got str"),
     ("geom an array of points", lambda c: geometry_points(c.points), ValueError, GEOM_MSG + r", got ndarray"),
     ("geom a GeometryObject (not its .geometry)",
      lambda c: geometry_points(c.prim_collision.geometryObjects[0]), ValueError, GEOM_MSG + r", got GeometryObject"),
     ("geom a Plane", lambda c: geometry_points(coal.Plane(np.array([0.0, 0.0, 1.0]), 0.0)), ValueError,
      GEOM_MSG + r", got Plane"),
     ("geom a mesh without vertices", lambda c: geometry_points(coal.BVHModelOBBRSS()), ValueError,
      r"geom: a mesh without vertices"),
     ("mesh_scale 0", lambda c: geometry_points(BOX, (0, 1, 1)), ValueError,
      r"mesh_scale must be 3 finite numbers > 0, got \(0, 1, 1\)"),
     ("mesh_scale -1", lambda c: geometry_points(BOX, (-1, 1, 1)), ValueError,
      r"mesh_scale must be 3 finite numbers > 0"),
     ("mesh_scale NaN", lambda c: geometry_points(BOX, (NAN, 1, 1)), ValueError, r"mesh_scale must be 3 finite"),
     ("mesh_scale inf", lambda c: geometry_points(BOX, (1, INF, 1)), ValueError, r"mesh_scale must be 3 finite"),
     ("mesh_scale of two", lambda c: geometry_points(BOX, (1, 1)), ValueError, r"mesh_scale must be 3 finite numbers"),
     ("mesh_scale a number", lambda c: geometry_points(BOX, 2.0), ValueError, r"mesh_scale must be 3 finite numbers"),
     ("mesh_scale a string", lambda c: geometry_points(BOX, "111"), ValueError, r"mesh_scale must be 3 finite"),
     ("mesh_scale None", lambda c: geometry_points(BOX, None), ValueError, r"mesh_scale must be 3 finite numbers"),
     ("mesh_scale strings", lambda c: geometry_points(BOX, ("1", "1", "1")), ValueError,
      r"mesh_scale must be 3 finite numbers"),
     ("mesh_scale bools", lambda c: geometry_points(BOX, (True, True, True)), ValueError,
      r"mesh_scale must be 3 finite"),
     )


def fit(c, **kw):
    """fit_capsules of the primitive robot's collision shapes with arguments changed."""
    return fit_capsules(kw.pop("model", c.prim.model), kw.pop("collision", c.prim_collision), **kw)


rows("fit_capsules",
     ("model None", lambda c: fit(c, model=None), ValueError, r"model must be a pinocchio\.Model, got None"),
     ("model a wbc.Robot", lambda c: fit(c, model=c.prim), ValueError, r"model must be a pinocchio\.Model"),
     ("collision None", lambda c: fit(c, collision=None), ValueError,
      r"collision must be a pinocchio\.GeometryModel, got None"),
     ("collision a list", lambda c: fit(c, collision=[]), ValueError, r"collision must be a pinocchio\.GeometryModel"),
     ("collision a string", lambda c: fit(c, collision="collision"), ValueError, r"collision must be a pinocchio"),
     ("visual a string", lambda c: fit(c, visual="visual"), ValueError,
      r"visual must be a pinocchio\.GeometryModel or None, got 'visual'"),
     ("visual a list", lambda c: fit(c, visual=[]), ValueError, r"visual must be a pinocchio\.GeometryModel or None"),
     ("collision of another model", lambda c: fit(c, model=c.two.model), ValueError,
      r"collision: geometry object '.*': its parentFrame '.*' is on joint '.*', its parentJoint is"),
     ("merge_below -0.01", lambda c: fit(c, merge_below=-0.01), ValueError, r"merge_below must be finite and >= 0"),
     ("merge_below NaN", lambda c: fit(c, merge_below=NAN), ValueError, r"merge_below must be finite and >= 0"),
     ("merge_below inf", lambda c: fit(c, merge_below=INF), ValueError, r"merge_below must be finite and >= 0"),
     ("merge_below a string", lambda c: fit(c, merge_below="0.03"), ValueError, r"merge_below must be a number"),
     ("merge_below True", lambda c: fit(c, merge_below=True), ValueError, r"merge_below must be a number"),
     ("merge_below a list", lambda c: fit(c, merge_below=[0.03]), ValueError, r"merge_below must be a single number"),
     ("split_above 0", lambda c: fit(c, split_above=0.0), ValueError, r"split_above must be finite and > 0"),
     ("split_above -1", lambda c: fit(c, split_above=-1.0), ValueError, r"split_above must be finite and > 0"),
     ("split_above NaN", lambda c: fit(c, split_above=NAN), ValueError, r"split_above must be finite and > 0"),
     ("split_above -inf", lambda c: fit(c, split_above=-INF), ValueError, r"split_above must be finite and > 0"),
     ("split_above a string", lambda c: fit(c, split_above="2.5"), ValueError, r"split_above must be a number > 0"),
     ("split_above True", lambda c: fit(c, split_above=True), ValueError, r"split_above must be a number > 0"),
     ("max_split 0", lambda c: fit(c, max_split=0), ValueError, r"max_split must be an integer >= 1, got 0"),
     ("max_split 1.5", lambda c: fit(c, max_split=1.5), ValueError, r"max_split must be an integer >= 1"),
     ("max_split '3'", lambda c: fit(c, max_split="3"), ValueError, r"max_split must be an integer >= 1"),
     ("max_split True", lambda c: fit(c, max_split=True), ValueError, r"max_split must be an integer >= 1"),
     ("max_split NaN", lambda c: fit(c, max_split=NAN), ValueError, r"max_split must be an integer >= 1"),
     ("directions 0", lambda c: fit(c, directions=0), ValueError, r"directions must be an integer >= 1, got 0"),
     ("directions -5", lambda c: fit(c, directions=-5), ValueError, r"directions must be an integer >= 1"),
     ("directions 1.5", lambda c: fit(c, directions=1.5), ValueError, r"directions must be an integer >= 1"),
     ("directions '200'", lambda c: fit(c, directions="200"), ValueError, r"directions must be an integer >= 1"),
     ("directions True", lambda c: fit(c, directions=True), ValueError, r"directions must be an integer >= 1"),
     )


@pytest.mark.parametrize("call, error, match", rows.params)
def test_bad_input(request, row_objects, call, error, match):
    check_row(request, row_objects, call, error, match)
