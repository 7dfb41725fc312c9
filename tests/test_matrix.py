"""The self-collision matrix (wbc.model.matrix) against independent computations: segment world
endpoints from pinocchio's frame placements (data.oMf, not the skeleton's joint-frame endpoints),
segment-segment distances by dense sampling of [0, 1]^2 polished with scipy, the matrix rules
re-derived on hand-made clearance arrays, and the shipped real robots' specs checked on a fresh
random sample (a different seed from the one that generated them)."""

from __future__ import annotations

import re
import tomllib
import warnings
from fractions import Fraction
from itertools import combinations

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import minimize

import wbc
from wbc.model.matrix import (
    NEVER_MARGIN,
    TOUCH,
    Exclusion,
    PairSamples,
    collision_matrix,
    endpoints,
    pair_clearance,
    sample_pairs,
)
from wbc.model.skeleton import build_skeleton
from wbc.model.urdf import example_robot_data

REAL = ["baxter", "talos", "g1", "tiago", "pr2", "icub", "dual_panda"]


# --- independent geometry -------------------------------------------------------------------------

def world_capsules(robot, segments, q) -> dict[str, tuple[np.ndarray, np.ndarray, float]]:
    """{segment: (world a, world b, radius)} from pinocchio's frame placements at q (robot coordinates)."""
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, robot.full(q))
    out = {}
    for s in segments:
        M = data.oMf[robot.model.getFrameId(s.frame)]
        out[s.name] = (M.act(np.asarray(s.a, dtype=float)), M.act(np.asarray(s.b, dtype=float)), float(s.radius))
    return out


def brute_distance(p0, p1, q0, q1, n: int = 101) -> float:
    """min |p(s) - q(t)| over [0, 1]^2: an n x n grid, then L-BFGS-B from the best grid point."""
    s = np.linspace(0.0, 1.0, n)
    u, v = p1 - p0, q1 - q0
    P, Q = p0 + s[:, None] * u, q0 + s[:, None] * v
    D2 = ((P[:, None, :] - Q[None, :, :]) ** 2).sum(-1)
    i, j = np.unravel_index(int(D2.argmin()), D2.shape)

    def f(x):
        r = p0 + x[0] * u - q0 - x[1] * v
        return float(r @ r), np.array([2.0 * r @ u, -2.0 * r @ v])

    res = minimize(f, [s[i], s[j]], jac=True, bounds=[(0.0, 1.0), (0.0, 1.0)], method="L-BFGS-B",
                   options=dict(ftol=1e-20, gtol=1e-15, maxiter=500))
    return float(np.sqrt(max(min(res.fun, D2[i, j]), 0.0)))


def exact_distance(p0, p1, q0, q1) -> np.ndarray:
    """Segment-segment distance, vectorised over leading axes: the minimum of a convex function on
    [0, 1]^2 is either the interior critical point of the two lines or on an edge (a point-segment
    distance). Checked against brute_distance in test_pair_clearance_matches_brute_force."""
    def point_segment(x, a, d):
        dd = np.einsum("...i,...i", d, d)
        t = np.clip(np.einsum("...i,...i", x - a, d) / np.where(dd > 0, dd, 1.0), 0.0, 1.0)
        return np.linalg.norm(x - a - t[..., None] * d, axis=-1)

    u, v, w = p1 - p0, q1 - q0, p0 - q0
    edges = [point_segment(p0, q0, v), point_segment(p1, q0, v), point_segment(q0, p0, u), point_segment(q1, p0, u)]
    a, b, c = (np.einsum("...i,...i", x, y) for x, y in ((u, u), (u, v), (v, v)))
    d, e = np.einsum("...i,...i", u, w), np.einsum("...i,...i", v, w)
    den = a * c - b * b
    ok = den > 1e-12 * np.maximum(a * c, 1e-300)
    s = np.where(ok, (b * e - c * d) / np.where(ok, den, 1.0), -1.0)
    t = np.where(ok, (a * e - b * d) / np.where(ok, den, 1.0), -1.0)
    inside = ok & (s >= 0) & (s <= 1) & (t >= 0) & (t <= 1)
    interior = np.linalg.norm(w + s[..., None] * u - t[..., None] * v, axis=-1)
    return np.min(edges + [np.where(inside, interior, np.inf)], axis=0)


def clearances(robot, segments, names, q) -> np.ndarray:
    """(pairs,) d - r_a - r_b of the named pairs at q, from world_capsules and exact_distance."""
    caps = world_capsules(robot, segments, q)
    P0, P1, Q0, Q1 = (np.array([caps[pair[k]][e] for pair in names]).reshape(-1, 3) for k, e in
                      ((0, 0), (0, 1), (1, 0), (1, 1)))
    r = np.array([caps[a][2] + caps[b][2] for a, b in names])
    return exact_distance(P0, P1, Q0, Q1) - r


def chain_adjacent(robot, segments) -> set[frozenset[str]]:
    """Segments on one joint's body, or on a body and the nearest ancestor body carrying a segment."""
    model = robot.model
    joint = {s.name: model.frames[model.getFrameId(s.frame)].parentJoint for s in segments}
    carriers = set(joint.values())
    out = set()
    for a, b in combinations(joint, 2):
        for x, y in ((a, b), (b, a)):
            p = model.parents[joint[x]] if joint[x] > 0 else -1
            while p > 0 and p not in carriers:
                p = model.parents[p]
            if joint[x] == joint[y] or p == joint[y]:
                out.add(frozenset((a, b)))
    return out


def comparable(matrix):
    """A collision_matrix result with NaN (the adjacent pairs' min_clearance) made comparable."""
    kept, excluded = matrix
    return kept, [(e.a, e.b, e.reason, e.contacts, e.samples, repr(e.min_clearance)) for e in excluded]


def need_robot_data():
    if example_robot_data() is None:
        pytest.skip("example-robot-data is not installed (pip install -e '.[robots]')")


# --- clearances ------------------------------------------------------------------------------------

@pytest.mark.parametrize("name", ["justin", "baxter", "pr2"])
def test_pair_clearance_matches_brute_force(name):
    """Every pair of segments (adjacent ones too, both orders) at the neutral posture and random
    configurations; pr2 has continuous joints (cos/sin coordinates), Justin a coupled torso joint,
    Baxter a sphere (a == b)."""
    if name != "justin":
        need_robot_data()
    robot = wbc.robots.load(name)
    segs = robot.skeleton.segments
    names = [(a.name, b.name) for a, b in combinations(segs, 2)]
    names += [(b, a) for a, b in names[::5]]
    rng = np.random.default_rng(5)
    for q in [robot.neutral()] + [robot.random_configuration(rng) for _ in range(3)]:
        caps = world_capsules(robot, segs, q)
        expected = np.array([brute_distance(caps[a][0], caps[a][1], caps[b][0], caps[b][1])
                             - caps[a][2] - caps[b][2] for a, b in names])
        np.testing.assert_allclose(pair_clearance(robot, segs, names, q), expected, rtol=0, atol=1e-6)
        np.testing.assert_allclose(clearances(robot, segs, names, q), expected, rtol=0, atol=1e-6)


@pytest.mark.parametrize("name", ["justin", "pr2"])
def test_endpoints_are_the_frames_placements(name):
    if name != "justin":
        need_robot_data()
    robot = wbc.robots.load(name)
    segs = robot.skeleton.segments
    q = robot.random_configuration(np.random.default_rng(2))
    A, B = endpoints(robot, build_skeleton(robot.model, segs, pairs=[]), q)
    caps = world_capsules(robot, segs, q)
    np.testing.assert_allclose(A, [caps[s.name][0] for s in segs], atol=1e-12)
    np.testing.assert_allclose(B, [caps[s.name][1] for s in segs], atol=1e-12)


@pytest.mark.parametrize("name", ["justin", "baxter", "pr2"])
def test_sample_pairs_matches_brute_force(name):
    """The names are every pair that is not a chain neighbour (computed from pinocchio's parents),
    and each row is the brute-force clearance at the seed's k-th random configuration."""
    if name != "justin":
        need_robot_data()
    robot = wbc.robots.load(name)
    segs = robot.skeleton.segments
    sampled = sample_pairs(robot, segs, samples=3, seed=11)
    adjacent = chain_adjacent(robot, segs)
    every = {frozenset((a.name, b.name)) for a, b in combinations(segs, 2)}
    assert {frozenset(p) for p in sampled.adjacent} == adjacent
    assert len(sampled.adjacent) == len(adjacent)
    assert {frozenset(p) for p in sampled.names} == every - adjacent
    assert len(sampled.names) == len(every - adjacent)
    assert sampled.clearance.shape == (3, len(sampled.names))
    rng = np.random.default_rng(11)
    for k in range(3):
        caps = world_capsules(robot, segs, robot.random_configuration(rng))
        expected = [brute_distance(caps[a][0], caps[a][1], caps[b][0], caps[b][1]) - caps[a][2] - caps[b][2]
                    for a, b in sampled.names]
        np.testing.assert_allclose(sampled.clearance[k], expected, rtol=0, atol=1e-6)


def test_sample_pairs_is_deterministic(justin):
    segs = justin.skeleton.segments
    one, two = sample_pairs(justin, segs, 40, seed=3), sample_pairs(justin, segs, 40, seed=3)
    assert one.names == two.names and one.adjacent == two.adjacent
    np.testing.assert_array_equal(one.clearance, two.clearance)
    other = sample_pairs(justin, segs, 40, seed=4)
    assert not np.array_equal(one.clearance, other.clearance)
    neutral = pair_clearance(justin, segs, one.names, justin.neutral())
    assert comparable(collision_matrix(one, neutral, 0.3)) == comparable(collision_matrix(two, neutral, 0.3))


def test_the_matrix_of_a_real_robot_is_reproducible():
    need_robot_data()
    robot = wbc.robots.load("baxter")
    segs = robot.skeleton.segments
    runs = [sample_pairs(robot, segs, 150, seed=9) for _ in range(2)]
    np.testing.assert_array_equal(runs[0].clearance, runs[1].clearance)
    neutral = pair_clearance(robot, segs, runs[0].names, robot.neutral())
    assert comparable(collision_matrix(runs[0], neutral, 0.1)) == comparable(collision_matrix(runs[1], neutral, 0.1))


# --- the rules on hand-made samples ----------------------------------------------------------------

def make(columns: dict[tuple[str, str], list[float]], adjacent=()) -> PairSamples:
    names = list(columns)
    return PairSamples(names, np.array([columns[p] for p in names], dtype=float).T.reshape(-1, len(names)),
                       list(adjacent))


def reasons(excluded: list[Exclusion]) -> dict[tuple[str, str], str]:
    return {(e.a, e.b): e.reason for e in excluded}


def test_the_rules_on_hand_made_clearances():
    n, d_start = 20, 0.1
    cols = {
        ("contact", "always"): [-0.02] * 19 + [0.5],        # in contact in 19 of 20 = 95 %
        ("touch", "always"): [TOUCH] * 19 + [0.5],           # exactly TOUCH counts as touching
        ("touch", "mixed"): [-0.01] * 10 + [0.005] * 9 + [0.4],
        ("almost", "always"): [-0.02] * 18 + [0.5, 0.5],     # 90 %: not always
        ("beyond", "touch"): [np.nextafter(TOUCH, 1.0)] * 20,  # just above TOUCH: not touching
        ("neutral", "contact"): [0.05] * 20,
        ("neutral", "zero"): [0.05] * 20,
        ("never", "exact"): [NEVER_MARGIN * d_start] * 20,   # exactly the never threshold: never
        ("never", "far"): [0.3] * 19 + [0.13],
        ("kept", "below"): [0.3] * 19 + [np.nextafter(NEVER_MARGIN * d_start, 0.0)],
        ("kept", "d_start"): [d_start] * 20,                 # beyond d_start but inside the margin: kept
        ("kept", "neutral"): [0.3] * 20,                     # the neutral clearance is below d_start
        ("kept", "some contact"): [-0.05] * 5 + [0.2] * 15,
    }
    neutral = {("neutral", "contact"): -0.01, ("neutral", "zero"): 0.0, ("kept", "neutral"): 0.05,
               ("kept", "some contact"): 0.2, ("never", "exact"): NEVER_MARGIN * d_start, ("never", "far"): 0.2,
               ("kept", "d_start"): 0.2,
               ("kept", "below"): 0.2, ("beyond", "touch"): 0.2, ("almost", "always"): 0.2,
               ("contact", "always"): -0.3, ("touch", "always"): 0.2, ("touch", "mixed"): 0.2}
    adjacent = [("x", "y"), ("y", "z")]
    sampled = make(cols, adjacent)
    kept, excluded = collision_matrix(sampled, np.array([neutral[p] for p in sampled.names]), d_start)
    why = reasons(excluded)
    assert why == {("x", "y"): "adjacent", ("y", "z"): "adjacent",
                   ("contact", "always"): "always", ("touch", "always"): "always", ("touch", "mixed"): "always",
                   ("neutral", "contact"): "neutral", ("neutral", "zero"): "neutral",
                   ("never", "exact"): "never", ("never", "far"): "never"}
    assert sorted(kept) == sorted([("almost", "always"), ("beyond", "touch"), ("kept", "below"),
                                   ("kept", "neutral"), ("kept", "some contact"), ("kept", "d_start")])
    by = {(e.a, e.b): e for e in excluded}
    assert by[("contact", "always")].contacts == 19 and by[("contact", "always")].samples == n
    assert by[("contact", "always")].min_clearance == pytest.approx(-0.3)  # the neutral's, below the samples'
    assert by[("touch", "mixed")].contacts == 19
    assert by[("never", "far")].min_clearance == pytest.approx(0.13)
    assert by[("never", "exact")].min_clearance == pytest.approx(NEVER_MARGIN * d_start)
    assert by[("neutral", "contact")].contacts == 0 and by[("neutral", "contact")].min_clearance == pytest.approx(-0.01)
    assert all(by[p].samples == n for p in by)
    assert "19 of 20" in by[("contact", "always")].why(d_start)
    assert "0.130" in by[("never", "far")].why(d_start) and "0.100" in by[("never", "far")].why(d_start)
    assert by[("x", "y")].why(d_start).startswith("adjacent")
    assert by[("neutral", "zero")].why(d_start).startswith("neutral")


@pytest.mark.parametrize("n, contacts, always, expected", [
    (20, 19, 0.95, "always"), (20, 18, 0.95, None), (100, 95, 0.95, "always"), (100, 94, 0.95, None),
    (2000, 1900, 0.95, "always"), (2000, 1899, 0.95, None), (10, 10, 1.0, "always"), (10, 9, 1.0, None),
    (4, 2, 0.5, "always"), (4, 1, 0.5, None)])
def test_the_always_fraction_at_its_threshold(n, contacts, always, expected):
    sampled = make({("a", "b"): [0.0] * contacts + [0.2] * (n - contacts)})
    kept, excluded = collision_matrix(sampled, np.array([0.2]), 0.1, always=always)
    if expected is None:
        assert kept == [("a", "b")] and excluded == []
    else:
        assert kept == [] and [(e.reason, e.contacts) for e in excluded] == [(expected, contacts)]


def test_always_at_an_exact_percentage_that_floats_round_up():
    sampled = make({("a", "b"): [0.0] * 7 + [0.2] * 93})
    kept, excluded = collision_matrix(sampled, np.array([0.2]), 0.1, always=0.07)
    assert [e.reason for e in excluded] == ["always"]


def test_no_samples_is_no_evidence_of_contact():
    sampled = PairSamples([("a", "b")], np.zeros((0, 1)), [])
    try:
        kept, excluded = collision_matrix(sampled, np.array([0.5]), 0.1)
    except ValueError:
        return
    assert all(e.reason != "always" for e in excluded)


@pytest.mark.parametrize("kwargs, argument", [
    (dict(d_start=0.0), "d_start"), (dict(d_start=-0.1), "d_start"), (dict(d_start=float("nan")), "d_start"),
    (dict(d_start="0.1"), "d_start"), (dict(d_start=True), "d_start"),
    (dict(always=1.01), "always"), (dict(always=0.0), "always"), (dict(always=-0.5), "always"),
    (dict(neutral=np.zeros(3)), "neutral"), (dict(neutral=np.zeros((2, 1))), "neutral"),
    (dict(neutral=np.zeros(1)), "neutral")])
def test_bad_arguments_raise_naming_them(kwargs, argument):
    sampled = make({("a", "b"): [0.2] * 5, ("c", "d"): [0.05] * 5})
    args = dict(sampled=sampled, neutral=np.array([0.2, 0.05]), d_start=0.1) | kwargs
    with pytest.raises(ValueError, match=argument):
        collision_matrix(**args)


@st.composite
def hand_made(draw):
    n = draw(st.integers(1, 40))
    d_start = draw(st.sampled_from([0.02, 0.1, 0.3]) | st.floats(0.001, 0.5))
    always = draw(st.sampled_from([0.5, 0.6, 0.75, 0.8, 0.9, 0.95, 1.0]))
    special = [-0.01, 0.0, TOUCH, np.nextafter(TOUCH, 1.0), d_start, np.nextafter(d_start, 0.0), 2 * d_start]
    ranges = {"low": (-0.05, TOUCH), "high": (0.0, 0.6), "far": (d_start, 0.6), "any": (-0.1, 0.6)}
    columns, neutral = [], []
    for _ in range(draw(st.integers(0, 6))):
        lo, hi = ranges[draw(st.sampled_from(list(ranges)))]
        value = st.floats(lo, hi) | st.sampled_from(special)
        main = draw(st.lists(value, min_size=n, max_size=n))
        stray = draw(st.lists(st.tuples(st.integers(0, n - 1), st.floats(-0.1, 0.6)), max_size=3))
        for k, x in stray:
            main[k] = x
        columns.append(main)
        neutral.append(draw(st.floats(-0.05, 0.6) | st.sampled_from(special)))
    names = [(f"a{k}", f"b{k}") for k in range(len(columns))]
    adjacent = [(f"x{k}", f"y{k}") for k in range(draw(st.integers(0, 3)))]
    clearance = np.array(columns, dtype=float).T.reshape(n, len(names))
    return PairSamples(names, clearance, adjacent), np.array(neutral, dtype=float), d_start, always


@settings(max_examples=300, deadline=None)
@given(hand_made())
def test_every_pair_is_kept_or_excluded_once_by_the_rules(case):
    sampled, neutral, d_start, always = case
    kept, excluded = collision_matrix(sampled, neutral, d_start, always=always)
    n = sampled.clearance.shape[0]
    listed = kept + [(e.a, e.b) for e in excluded]
    assert sorted(listed) == sorted(sampled.names + sampled.adjacent)  # each exactly once
    assert {(e.a, e.b) for e in excluded if e.reason == "adjacent"} == set(sampled.adjacent)
    share = Fraction(always).limit_denominator(100)
    by = {(e.a, e.b): e for e in excluded}
    for k, pair in enumerate(sampled.names):
        col = sampled.clearance[:, k]
        touching = int(np.sum(col <= TOUCH))
        is_always = Fraction(touching, n) >= share
        low = min(float(col.min()), float(neutral[k]))
        if is_always:
            expected = "always"
        elif neutral[k] <= 0.0:
            expected = "neutral"
        elif low >= NEVER_MARGIN * d_start:
            expected = "never"
        else:
            expected = None
        if pair in kept:
            assert not is_always and neutral[k] > 0.0 and low < NEVER_MARGIN * d_start
        assert (by[pair].reason if pair in by else None) == expected, pair
        if expected is not None:
            e = by[pair]
            assert e.samples == n and e.min_clearance == pytest.approx(low)
            assert e.contacts == {"always": touching, "neutral": int(np.sum(col <= 0.0)), "never": 0}[expected]


# --- the shipped real robots' specs ----------------------------------------------------------------

def commented_exclusions(name: str) -> dict[tuple[str, str], tuple[str, float | None]]:
    """{pair: (reason, the stated smallest clearance for "never")} from robots/<name>/robot.toml."""
    text = (wbc.robots.HERE / name / "robot.toml").read_text()
    out = {}
    for line in text.splitlines():
        m = re.match(r'\s*\["([^"]+)",\s*"([^"]+)"\],\s*#\s*(adjacent|neutral|always|never):(.*)$', line)
        if m:
            low = re.search(r"clearance >= (-?[\d.]+) m", m.group(4))
            out[(m.group(1), m.group(2))] = (m.group(3), float(low.group(1)) if low else None)
    spec = tomllib.loads(text)
    assert {tuple(p) for p in spec.get("exclude", [])} == set(out), "every exclusion carries a reason comment"
    return out


@pytest.mark.parametrize("name", REAL)
def test_no_kept_pair_is_in_contact_at_the_neutral_posture(name):
    need_robot_data()
    robot = wbc.robots.load(name)
    names = [(p.a, p.b) for p in robot.skeleton.pairs]
    assert names
    c = clearances(robot, robot.skeleton.segments, names, robot.neutral())
    assert np.all(c > 0.0), [(p, float(x)) for p, x in zip(names, c, strict=True) if not x > 0.0]
    excluded = commented_exclusions(name)
    assert not {frozenset(p) for p in names} & {frozenset(p) for p in excluded}


@pytest.mark.parametrize("name", REAL)
def test_never_pairs_stay_beyond_d_start_in_a_fresh_sample(name):
    """The spec's "never" pairs (from its exclude comments), at 2000 new random configurations
    (seed 20240607; the specs were generated with seed 0): sampling can miss rare close
    configurations, so a few violations are allowed (at most 1 % of the samples per robot); each
    is reported as a warning with its pair, count and the worst clearance."""
    need_robot_data()
    robot = wbc.robots.load(name)
    d_start = robot.d_start
    assert d_start is not None and d_start > 0
    never = {p: low for p, (why, low) in commented_exclusions(name).items() if why == "never"}
    assert never, f"{name}: no 'never' exclusions"
    assert all(low is not None and low >= NEVER_MARGIN * d_start for low in never.values())
    pairs = list(never)
    rng = np.random.default_rng(20240607)
    samples = 2000
    c = np.array([clearances(robot, robot.skeleton.segments, pairs, robot.random_configuration(rng))
                  for _ in range(samples)])
    close = c < d_start
    bad_samples = int(close.any(axis=1).sum())
    for k in np.flatnonzero(close.any(axis=0)):
        warnings.warn(f"{name}: 'never' pair {pairs[k]} within d_start {d_start} m in {int(close[:, k].sum())} of "
                      f"{samples} fresh samples, smallest clearance {c[:, k].min():.4f} m (spec states "
                      f">= {never[pairs[k]]:.3f} m)", stacklevel=1)
    assert bad_samples <= 0.01 * samples, f"{name}: {bad_samples} samples bring a 'never' pair within d_start"
    assert c.min() > 0.0, f"{name}: a 'never' pair comes into contact"
