"""The TSID benchmark (benchmarks/bench_tsid.py): the pipe protocol against a fake worker that
serves with the real worker's loop, the problem description sent to TSID against our controller,
and the venv builder's shortcuts and errors. None of it needs TSID; the comparison itself is a slow
test that runs only where build/tsid-venv was built (``python benchmarks/run.py --only tsid``)."""

import json
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

BENCH = Path(__file__).resolve().parents[1] / "benchmarks"
sys.path.insert(0, str(BENCH))
import bench_tsid  # noqa: E402

import wbc  # noqa: E402
from wbc.sim.scenarios import justin_stack  # noqa: E402

FAKE = """
import sys
sys.path.insert(0, {bench!r})
import numpy as np
import tsid_worker

def setup(problem):
    if problem.get("fail"):
        raise ValueError("no such robot")
    print("noise on stdout")  # the worker's stdout is stderr: this must not reach the replies
    n = problem["n"]

    def tick(t, q, v, out):
        out[:n] = q + 2.0 * v + t
        out[n] = 1e-6 * t
        out[n + 1] = 0.0

    return {{"nq": n, "nv": n, "echo": problem["echo"]}}, tick

tsid_worker.main(setup)
"""


@pytest.fixture
def fake(tmp_path):
    script = tmp_path / "fake_worker.py"
    script.write_text(textwrap.dedent(FAKE.format(bench=str(BENCH))))
    return [sys.executable, str(script)]


def test_ticks_go_through_the_pipes_with_the_workers_framing(fake):
    with bench_tsid.Worker(fake, {"n": 3, "echo": [1.5, "x"]}) as w:
        assert w.info == {"nq": 3, "nv": 3, "echo": [1.5, "x"]}
        for k in range(5):
            q, v = np.arange(3.0) + k, np.full(3, 0.5 * k)
            reply = w.tick(w.request(0.1 * k, q, v))
            np.testing.assert_array_equal(reply[:3], q + 2.0 * v + 0.1 * k)
            assert reply[3] == pytest.approx(1e-7 * k) and reply[4] == 0.0
        with pytest.raises(ValueError, match=r"takes q \(3,\) and v \(3,\)"):
            w.request(0.0, np.zeros(4), np.zeros(3))
    assert w.proc.returncode == 0  # closing stdin ended it


def test_a_worker_that_cannot_build_its_problem_says_why(fake):
    with pytest.raises(RuntimeError, match="did not start: ValueError: no such robot"):
        bench_tsid.Worker(fake, {"fail": True})


def test_the_warm_up_calls_are_dropped_round_by_round():
    rounds, warm, n = 3, 2, 4
    times = [100 * r + k for r in range(rounds) for k in range(warm + n)]
    np.testing.assert_array_equal(bench_tsid.pooled_times(times, rounds, n),
                                  [100 * r + k for r in range(rounds) for k in range(warm, warm + n)])
    with pytest.raises(ValueError, match="are not 3 rounds"):
        bench_tsid.pooled_times(times[:-1], rounds, n)


@pytest.fixture(scope="module")
def free(justin):
    return bench_tsid.free_robot(justin)


def test_the_free_robot_is_justins_model_with_torso_4_actuated_and_no_pairs(justin, free):
    assert free.model is justin.model and free.nv == justin.nv + 1 == 18
    assert not free.coupled and len(free.skeleton.pairs) == 0
    np.testing.assert_array_equal(free.neutral(), justin.full(justin.neutral()))
    assert {a: f.tcp for a, f in free.arms.items()} == {a: f.tcp for a, f in justin.arms.items()}


def test_our_side_is_justin_stack_without_the_avoidance(free):
    ctrl = bench_tsid.controller(free)
    with pytest.warns(UserWarning, match="no skeleton pair"):
        stack = justin_stack(free, "qp")
    assert ctrl.mode == "qp" and ctrl.task_names == [n for n in stack.task_names if n != "skeleton"]
    assert ctrl.qp.P == 0 and ctrl.levels is None


def test_the_problem_sent_to_tsid_is_our_controllers(free):
    ctrl = bench_tsid.controller(free)
    desc = json.loads(json.dumps(bench_tsid.problem(ctrl)))  # what the pipe carries
    assert desc["urdf"] == str(free.urdf_path) and desc["joints"] == list(free.model.names)[1:]
    np.testing.assert_array_equal(desc["torque_limit"], ctrl.qp.torque.limit)
    np.testing.assert_array_equal(desc["lower"], free.lower_v)
    np.testing.assert_array_equal(desc["upper"], free.upper_v)
    np.testing.assert_array_equal(desc["speed_limit"], free.speed_limit)
    assert desc["dt"] == ctrl.period
    tcps = ctrl.tasks[1:1 + len(free.arms)]
    assert [f["frame"] for f in desc["frames"]] == [t.frame for t in tcps] == ["left_tcp", "right_tcp"]
    rate = ctrl.loop_rates[0]
    for f, task in zip(desc["frames"], tcps, strict=True):
        R, p = task.target_at(0.0)
        T = np.array(f["target"])
        np.testing.assert_array_equal(T[:3, :3], R)
        np.testing.assert_array_equal(T[:3, 3], p)
        np.testing.assert_array_equal(f["stiffness"], np.concatenate([task.Kp, task.Kr]))
        assert f["damping_ratio"] == task.damping_ratio and f["weight"] == bench_tsid.WEIGHT
        kp = np.array(f["stiffness"]) / np.array(f["inertia"])
        np.testing.assert_allclose(f["kp"], kp)
        np.testing.assert_allclose(f["kd"], np.minimum(2.0 * task.damping_ratio * np.sqrt(kp), rate))
    (posture,) = [t for t in ctrl.tasks if t.name == "posture"]
    p = desc["posture"]
    np.testing.assert_array_equal(p["q_ref"], posture.q_ref)
    np.testing.assert_array_equal(p["stiffness"], posture.stiffness)
    np.testing.assert_allclose(p["kp"], posture.stiffness / p["inertia"])
    np.testing.assert_allclose(p["kd"], 2.0 * np.sqrt(np.array(p["kp"])))
    # the inertias are the neutral posture's: the TCP's operational-space inertia, the mean joint inertia
    st = wbc.State(free)
    st.update(free.neutral(), np.zeros(free.nv))
    J = st.frame("left_tcp").J
    np.testing.assert_allclose(desc["frames"][0]["inertia"], np.diag(np.linalg.inv(J @ st.Minv @ J.T)))
    assert p["inertia"] == pytest.approx(np.trace(st.M) / free.nv)


def test_a_built_venv_is_not_built_again(tmp_path):
    venv = tmp_path / "venv"
    (venv / "bin").mkdir(parents=True)
    (venv / "bin" / "python").write_text("")
    (venv / bench_tsid.MARKER).write_text("\n".join(bench_tsid.REQUIREMENTS))
    assert bench_tsid.ensure_venv(venv, python3="no-such-python") == venv / "bin" / "python"


def test_a_venv_that_cannot_be_built_raises_tsid_unavailable(tmp_path):
    with pytest.raises(bench_tsid.TsidUnavailable, match="no 'no-such-python' on PATH"):
        bench_tsid.ensure_venv(tmp_path / "venv", python3="no-such-python")
    failing = tmp_path / "python3"
    failing.write_text("#!/bin/sh\necho 'no network' >&2\nexit 3\n")
    failing.chmod(0o755)
    with pytest.raises(bench_tsid.TsidUnavailable, match="exited 3:\nno network"):
        bench_tsid.ensure_venv(tmp_path / "venv", python3=str(failing))
    assert not (tmp_path / "venv" / bench_tsid.MARKER).exists()


def test_the_workers_library_folder_comes_first(tmp_path, monkeypatch):
    lib = tmp_path / "lib" / "python3.11" / "site-packages" / "cmeel.prefix" / "lib"
    lib.mkdir(parents=True)
    monkeypatch.setenv("LD_LIBRARY_PATH", "/elsewhere")
    assert bench_tsid.worker_env(tmp_path)["LD_LIBRARY_PATH"] == f"{lib}:/elsewhere"


@pytest.mark.slow
@pytest.mark.skipif(not (bench_tsid.VENV / bench_tsid.MARKER).is_file(),
                    reason="TSID's venv is not built (python benchmarks/run.py --only tsid builds it)")
def test_tsid_and_ours_give_torques_within_the_limits_on_the_experiments(justin):
    import bench_tick

    states = bench_tick.trajectory(justin, "sum")[::50]
    res = bench_tsid.run(states, rounds=2, subset=len(states))
    assert res["tsid_failures"] == 0 and res["states"] == len(states)
    assert max(res["max_torque_share"].values()) <= 1.0 + 1e-6
    c = res["controllers"]
    assert c["ours"]["n"] == c["tsid"]["n"] == 2 * len(states)
    assert 0 < c["tsid"]["median_us"] < c["tsid_round_trip"]["median_us"]
    assert np.isfinite(res["ratio"]["median_us"]) and "ours / TSID" in bench_tsid.report(res)


def _result(ours_us: float, tsid_us: float) -> dict:
    """A run()'s result with these medians (the other figures made up)."""
    s = {"ours": ours_us, "tsid": tsid_us, "tsid_round_trip": tsid_us + 15.0}
    controllers = {k: {"median_us": m, "p99_us": 2 * m, "p999_us": 3 * m, "n": 20} for k, m in s.items()}
    ratio = {k: controllers["ours"][k] / controllers["tsid"][k] for k in ("median_us", "p99_us", "p999_us")}
    return {"states": 10, "rounds": 2, "solved_share": 0.02, "tsid_failures": 0,
            "tsid": {"versions": {"tsid": "1.7.1", "pin": "3.4.0", "eiquadprog": "1.2.9"}, "n_var": 18, "n_eq": 0,
                     "n_in": 36},
            "ours_qp": {"variables": 20, "rows": 36, "answered": {"active set": 1}},
            "max_torque_share": {"ours": 0.5, "tsid": 0.9},
            "torque_difference": {"median_nm": 40.0, "max_nm": 300.0, "median_relative": 0.3, "max_relative": 1.5},
            "controllers": controllers, "ratio": ratio, "target_met": ratio["median_us"] <= bench_tsid.TARGET}


@pytest.mark.parametrize(("ours", "verdict"), [(50.0, "met"), (80.0, "not met")])
def test_the_report_and_the_section_give_the_ratio_and_the_target(ours, verdict):
    import run

    res = _result(ours, 40.0)
    assert f"ours / TSID: median {ours / 40.0:.2f}, p99 {ours / 40.0:.2f}; target median <= 1.5x: {verdict}" \
        in bench_tsid.report(res)
    text = "\n".join(run.tsid_markdown(res, "today"))
    assert "## Against TSID on the collision-free problem" in text and "Measured today" in text
    assert f"our median at most 1.5x TSID's: {ours / 40.0:.2f}x, {verdict}" in text
    assert "| TSID (its own time) | 40.0 | 80.0 | 120.0 |" in text


def test_a_tsid_that_could_not_be_set_up_is_an_entry_of_the_section():
    import run

    text = "\n".join(run.tsid_markdown({"error": "TSID benchmark unavailable: no network"}, "today"))
    assert text.endswith("TSID benchmark unavailable: no network") and "## Against TSID" in text
