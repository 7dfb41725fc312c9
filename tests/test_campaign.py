"""Monte Carlo push campaigns (wbc.sim.campaign): randomised pushes through the other arm, hand
into the torso, elbow into the torso, in both modes, on Justin (40-200 N) and on Baxter from
example-robot-data (10-50 N: its shoulders give 50 N m, a 200 N push at the gripper overpowers
them). A subset always runs; `make test-slow` runs the full set (500 per mode on Justin, 100 per
mode on Baxter) and prints the figures. Each run's seed is in its outcome. The resist rule (which pushes
the drives can hold) and the outcome records are checked here too; running at scale is
tests/test_campaign_scale.py, the report tests/test_campaign_report.py."""

import dataclasses
import json

import numpy as np
import pinocchio as pin
import pytest
import wbc.robots
from conftest import build_baxter

import wbc
from wbc.sim.campaign import (
    GROUPS,
    KINDS,
    Outcome,
    draw_pushes,
    push_log,
    resist_group,
    resist_ratio,
    run_push,
    summaries,
    summary,
    within_drives,
)
from wbc.sim.scenarios import D_START

FULL = {"justin": 500, "baxter": 100}
FORCES = {"justin": (40.0, 200.0), "baxter": (10.0, 50.0)}
#: the peak speed allowed, a fraction of the speed limits, over the whole run: on Justin 1.8 (measured
#: 1.73 in sum mode, 1.09 in qp: the release of a 200 N push through the other arm lets the pushed arm
#: rebound, which the damping budget shared by two terms with the 3 ms untold-delay margin damps less
#: than the earlier per-term bound did, 1.2; docs/theory.md "Delay"); Baxter's wrists (effective
#: inertia ~1e-3 kg m^2) are pushed to 1.5x by a 50 N push into the torso
SPEED = {"justin": 1.8, "baxter": 2.0}


@pytest.fixture(scope="module")
def baxter():
    return build_baxter()


def robots(justin, baxter):
    return {"justin": justin, "baxter": baxter}


#: contacts allowed in the full campaign, all of them among the pushes beyond the drives: none, except
#: Baxter in qp mode, where the QP's soft barrier gives way to the torque limits of its 50 N m
#: shoulders under pushes of up to 50 N its drives cannot hold (measured: 2 of 100, 3.6 cm deep at
#: most, seed 60 at resist ratio 1.13; the sum mode, protecting the avoidance torque first, has none)
CONTACTS = {("baxter", "qp"): (3, 0.04)}


def check(outcomes, name, mode):
    """No contact among the pushes within the drives (at neutral and on the way) and at most
    CONTACTS among the others, |v| within SPEED of the speed limits (1.8x on Justin under pushes
    up to 200 N), no joint past its position limits, the commanded torque within the effort limits."""
    s = summary(outcomes)
    print(f"\n{name} {mode}: {s}")
    within = [o for o in outcomes if o.group == "resistible"]
    assert not any(o.contact for o in within), [o for o in within if o.contact][:3]
    allowed, depth = CONTACTS.get((name, mode), (0, 0.0))
    assert s["contacts"] <= allowed and s["worst_clearance"] > -depth, [o for o in outcomes if o.contact][:3]
    assert s["speed"] <= SPEED[name], max(outcomes, key=lambda o: o.speed)
    assert s["beyond"] <= 1e-12, max(outcomes, key=lambda o: o.beyond)
    assert s["torque"] <= 1.0 + 1e-9
    return s


def test_pushes_are_reproducible_and_cover_the_kinds(justin):
    a, b = draw_pushes(justin, 9, seed=3), draw_pushes(justin, 9, seed=3)
    assert a == b and {p.kind for p in a} == set(KINDS)
    assert {p.frame for p in a} >= {"left_tcp", "right_tcp"}
    assert all(40.0 <= p.force <= 200.0 for p in a)
    assert [p.seed for p in a] == list(range(3, 12))
    with pytest.raises(ValueError, match="forces must be"):
        draw_pushes(justin, 3, forces=(0.0, 10.0))
    with pytest.raises(ValueError, match="kinds must be one of"):
        draw_pushes(justin, 3, kinds=("kick",))


@pytest.mark.parametrize("mode", ["sum", "qp"])
@pytest.mark.parametrize("name, n", [("justin", 9), ("baxter", 6)])
def test_a_campaign_subset(justin, baxter, name, n, mode):
    robot = robots(justin, baxter)[name]
    outcomes = [run_push(robot, p, mode) for p in draw_pushes(robot, n, seed=1000, forces=FORCES[name])]
    check(outcomes, name, mode)
    assert min(o.min_clearance for o in outcomes) < D_START  # the pushes bring capsules within reach of the avoidance


@pytest.mark.slow
@pytest.mark.parametrize("mode", ["sum", "qp"])
@pytest.mark.parametrize("name", ["justin", "baxter"])
def test_the_full_campaign(justin, baxter, name, mode):
    robot = robots(justin, baxter)[name]
    outcomes = [run_push(robot, p, mode) for p in draw_pushes(robot, FULL[name], seed=0, forces=FORCES[name])]
    s = check(outcomes, name, mode)
    assert s["runs"] == FULL[name]


def test_the_resist_rule_is_the_static_torque_against_the_effort_limits(justin):
    """resist_ratio = max_i (|J_f^T F|_i + |g_i|) / effort_i at the neutral posture, F along the direction
    from the pushed frame to the target; checked against the State's Jacobian and gravity torque."""
    st = wbc.State(justin)
    st.update(justin.neutral(), np.zeros(justin.nv))
    for p in draw_pushes(justin, 6, seed=5):
        fs = st.frame(p.frame)
        u = (np.asarray(p.target) - fs.p) / np.linalg.norm(np.asarray(p.target) - fs.p)
        want = np.max((np.abs(fs.J[:3].T @ (p.force * u)) + np.abs(st.g)) / justin.torque_limit)
        assert resist_ratio(justin, p) == pytest.approx(want, rel=1e-12) and p.resist_ratio == resist_ratio(justin, p)
    p = draw_pushes(justin, 1)[0]
    still = dataclasses.replace(p, force=0.0)
    assert resist_ratio(justin, still) == pytest.approx(np.max(np.abs(st.g) / justin.torque_limit))
    assert resist_ratio(justin, dataclasses.replace(p, force=2 * p.force)) > resist_ratio(justin, p)
    assert (resist_group(1.0), resist_group(1.0 + 1e-9), resist_group(np.nan)) == ("resistible", "overpowering",
                                                                                     "unrated")


def test_pushes_within_and_beyond_the_drives_are_summarised_apart():
    """The shipped Baxter's drives hold some pushes of 10-200 N at neutral and not others (its
    shoulders give 50 N m); a run whose path ratio exceeds 1 is beyond the drives on the way. summary
    counts the three groups, summaries keeps them apart."""
    baxter = wbc.robots.load("baxter")
    pushes = draw_pushes(baxter, 6, seed=0, forces=(10.0, 200.0))
    assert {p.group for p in pushes} == {"resistible", "overpowering"}
    fields = dict(min_clearance=0.1, contact=False, contact_force=np.nan, speed=0.5, torque=0.5, beyond=0.0,
                  fallbacks=0, robot="baxter")
    within = [p for p in pushes if p.resist_ratio <= 1]
    path = {within[0].seed: 1.5}  # one resistible push that went beyond the drives on its way
    outcomes = [Outcome(p, "sum", **fields, path_ratio=path.get(p.seed, 0.9)) for p in pushes]
    assert outcomes[pushes.index(within[0])].group == "overpowering_on_the_way"
    assert dataclasses.replace(outcomes[0], path_ratio=np.nan).group == pushes[0].group  # not measured: the push's
    s = summary(outcomes)
    assert s["resistible"] == len(within) - 1 and s["overpowering_on_the_way"] == 1
    assert s["overpowering"] == 6 - len(within) and sum(s[g] for g in GROUPS) == 6
    apart = summaries(outcomes)
    assert set(apart) == {("baxter", "sum", g) for g in GROUPS}
    assert apart["baxter", "sum", "overpowering"]["runs"] == s["overpowering"]


def test_an_outcome_record_reads_back_equal(justin):
    """Outcome.to_dict is strict JSON (nan as null, inf as "inf") and from_dict reads it back equal."""
    o = dataclasses.replace(run_push(justin, draw_pushes(justin, 1)[0], "qp", duration=0.4), min_clearance=np.inf)
    assert o.robot == "justin" and o.d_start == D_START and o.duration == 0.4 and np.isnan(o.contact_force)
    line = json.dumps(o.to_dict(), allow_nan=False)
    assert '"contact_force": null' in line and '"min_clearance": "inf"' in line
    back = Outcome.from_dict(json.loads(line))
    assert back.same(o) and back.push == o.push and not o.same(dataclasses.replace(o, speed=o.speed + 1e-16 + 1e-12))
    record = o.to_dict()
    del record["seed"]
    with pytest.raises(ValueError, match="no field 'seed'"):
        Outcome.from_dict(record)


def test_pushes_within_the_drives_are_capped_at_their_share():
    """draw_pushes(within=share): each force min(drawn, share min_i (effort_i - |g_i|) / |J^T u|_i),
    the largest whose holding torque takes that share of what each loaded drive has left after
    gravity; share 1 is a resist ratio of exactly 1 where capped; an uncapped push keeps its drawn
    force. TALOS (wrists of 3 N m) is capped on every push of 40-200 N."""
    from wbc.sim.campaign import _holding_torques, resist_ratio, within_drives

    talos = wbc.robots.load("talos")
    drawn = draw_pushes(talos, 6, seed=2)
    for share in (1.0, 0.5):
        capped = draw_pushes(talos, 6, seed=2, within=share)
        for d, c in zip(drawn, capped, strict=True):
            a, b = _holding_torques(talos, c)
            loaded = a > 1e-12
            assert c.force <= d.force and c.resist_ratio <= 1.0 + 1e-9
            assert c.resist_ratio == pytest.approx(resist_ratio(talos, c))
            assert np.all(c.force * a[loaded] <= share * (talos.torque_limit - b)[loaded] + 1e-9)
            if share == 1.0 and 0 < c.force < d.force:
                assert c.resist_ratio == pytest.approx(1.0, abs=1e-9)
        assert all(c.force < d.force for d, c in zip(drawn, capped, strict=True))
    light = dataclasses.replace(drawn[0], force=1.0)
    assert within_drives(talos, light).force == 1.0
    with pytest.raises(ValueError, match="share must be in"):
        within_drives(talos, light, 1.5)


def test_the_path_ratio_is_the_resist_ratio_at_every_tick_of_the_run():
    """Outcome.path_ratio against pinocchio on the run's own log: max over the ticks (none touches
    here) of max_i (|J_f(q)^T f|_i + |g_i(q)|) / effort_i with the push's recorded force f and the
    recorded q; at least the neutral ratio of the force actually applied there."""
    talos = wbc.robots.load("talos")
    push = within_drives(talos, draw_pushes(talos, 3, seed=4)[2], 0.5)
    out = run_push(talos, push, "sum", duration=0.6)
    log = push_log(talos, push, "sum", duration=0.6)
    assert not out.contact and out.min_clearance == log.min_clearance
    model, data = talos.model, talos.model.createData()
    fid = talos.frame_id(push.frame)
    f_all = log.forces[f"push_{push.frame}"]
    worst = 0.0
    for q, f in zip(log.q, f_all, strict=True):
        if not f.any():
            continue
        qm = talos.full(q)
        pin.computeJointJacobians(model, data, qm)
        pin.updateFramePlacements(model, data)
        J = pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)[:3] @ talos.coupling
        g = talos.coupling.T @ pin.computeGeneralizedGravity(model, data, qm)
        worst = max(worst, float(np.max((np.abs(J.T @ f) + np.abs(g)) / talos.torque_limit)))
    assert out.path_ratio == pytest.approx(worst, rel=1e-9)
    assert 0.0 < out.path_ratio < 1.0 and out.group == "resistible"
