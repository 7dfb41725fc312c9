"""Campaigns at scale (wbc.sim.campaign.run_campaign): the same per-seed outcomes whether the runs go
one after the other in this process, to local worker processes, or to a 2-worker Dask LocalCluster;
outcomes appended to a JSONL file as they finish, so that an interrupted campaign resumes without
running a run twice and ends with the outcomes of a straight run."""

import json
import multiprocessing

import pytest
import wbc.robots

from wbc.sim.campaign import (
    Outcome,
    campaign_key,
    draw_pushes,
    read_outcomes,
    run_campaign,
)
from wbc.sim.scenarios import arm_stack, justin_stack

N, MODES, DURATION = 4, ("sum", "qp"), 0.6  #: 4 pushes x 2 modes, 0.6 s each: 8 short runs


def same(a: list[Outcome], b: list[Outcome]) -> bool:
    return len(a) == len(b) and all(x.same(y) for x, y in zip(a, b, strict=True))


@pytest.fixture(scope="module")
def straight():
    """The campaign run one run after the other in this process, no file."""
    return run_campaign("justin", N, MODES, DURATION, workers=1, progress=False)


def test_a_straight_campaign_is_every_push_in_every_mode(straight):
    pushes = draw_pushes(wbc.robots.load("justin"), N)
    assert [(o.push, o.mode) for o in straight] == [(p, m) for p in pushes for m in MODES]
    assert all(o.robot == "justin" and o.duration == DURATION for o in straight)


def test_local_processes_give_the_straight_results(straight):
    assert same(run_campaign("justin", N, MODES, DURATION, workers=2, progress=False), straight)
    assert not multiprocessing.active_children()  # the pool is shut down


def test_scheduler_local_starts_a_cluster_and_closes_it(straight, tmp_path):
    dask = pytest.importorskip("dask")
    pytest.importorskip("distributed")
    with dask.config.set(temporary_directory=str(tmp_path)):
        out = run_campaign("justin", 1, MODES, DURATION, scheduler="local", workers=2, progress=False)
    assert same(out, straight[:2]) and not multiprocessing.active_children()


def test_a_two_worker_dask_local_cluster_gives_the_local_results(straight, tmp_path):
    """The issue's done-when: the same campaign on a 2-worker LocalCluster, by its address and by a
    Client, gives per-seed outcomes identical to the local run's."""
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                                  local_directory=str(tmp_path)) as cluster:
        by_address = run_campaign("justin", N, MODES, DURATION, scheduler=cluster.scheduler_address, progress=False,
                                  jsonl=tmp_path / "c.jsonl")
        with distributed.Client(cluster) as client:
            assert len(client.scheduler_info()["workers"]) == 2
            by_client = run_campaign("justin", N, MODES, DURATION, scheduler=client, progress=False)
    assert same(by_address, straight) and same(by_client, straight)
    written = read_outcomes(tmp_path / "c.jsonl")  # in the order the runs finished
    assert same(sorted(written, key=lambda o: (o.push.seed, MODES.index(o.mode))), straight)


def test_outcomes_are_appended_as_named_records(tmp_path, straight):
    path = tmp_path / "c.jsonl"
    run_campaign("justin", 2, MODES, DURATION, workers=1, progress=False, jsonl=path)
    lines = [json.loads(line) for line in path.read_text().splitlines()]
    key = campaign_key("justin", DURATION, arm_stack)  # the default controller
    assert len(lines) == 4 and all(r["campaign"] == key for r in lines)
    assert {"robot", "mode", "seed", "kind", "frame", "target", "force", "resist_ratio", "min_clearance", "contact",
            "contact_force", "speed", "torque", "beyond", "fallbacks", "d_start", "duration"} <= set(lines[0])
    assert same(read_outcomes(path, key), straight[:4])


def test_an_interrupted_campaign_resumes_without_running_a_run_twice(tmp_path, straight):
    """A campaign stopped by an error at its fifth run, started again on the same file, runs only the
    runs missing from it (the first two pushes are done before the campaign grows to four) and returns
    the straight run's outcomes."""
    path, calls = tmp_path / "c.jsonl", []

    def flaky(robot, mode):
        calls.append(mode)
        if len(calls) == 5:
            raise RuntimeError("the machine went down")
        return justin_stack(robot, mode)

    with pytest.raises(RuntimeError, match="went down") as err:
        run_campaign("justin", N, MODES, DURATION, workers=1, progress=False, jsonl=path, key="k",
                     make_controller=flaky)
    assert "seed 2, mode 'sum'" in str(err.value.__notes__)
    assert len(path.read_text().splitlines()) == 4

    def counted(robot, mode):
        calls.append(mode)
        return justin_stack(robot, mode)

    calls.clear()
    out = run_campaign("justin", N, MODES, DURATION, workers=1, progress=False, jsonl=path, key="k",
                       make_controller=counted)
    assert len(calls) == 4 and same(out, straight)
    assert len(path.read_text().splitlines()) == 8
    calls.clear()
    assert same(run_campaign("justin", N, MODES, DURATION, workers=2, progress=False, jsonl=path, key="k"), straight)
    assert not calls and len(path.read_text().splitlines()) == 8


def test_a_line_cut_short_by_a_kill_is_run_again(tmp_path, straight):
    path = tmp_path / "c.jsonl"
    run_campaign("justin", 1, MODES, DURATION, workers=1, progress=False, jsonl=path)
    text = path.read_text()
    path.write_text(text + text.splitlines()[0][:40])  # killed while writing a third line
    assert len(read_outcomes(path)) == 2
    out = run_campaign("justin", 2, MODES, DURATION, workers=1, progress=False, jsonl=path)
    assert same(out, straight[:4]) and len(path.read_text().splitlines()) == 4
    assert path.read_text().endswith("\n")


def test_lines_of_another_campaign_are_left_alone(tmp_path, straight):
    path = tmp_path / "c.jsonl"
    run_campaign("justin", 1, ("sum",), 0.4, workers=1, progress=False, jsonl=path)
    out = run_campaign("justin", 1, ("sum",), DURATION, workers=1, progress=False, jsonl=path)
    assert same(out, straight[:1]) and len(read_outcomes(path)) == 2
    assert len(read_outcomes(path, campaign_key("justin", 0.4))) == 1


def test_bad_inputs_are_named(tmp_path):
    justin = wbc.robots.load("justin")
    with pytest.raises(ValueError, match="robot 'nao' is neither a shipped robot"):
        run_campaign("nao", 1)
    with pytest.raises(ValueError, match="got the Robot 'justin': pass its name"):
        run_campaign(justin, 1)
    with pytest.raises(ValueError, match="modes must be one of"):
        run_campaign("justin", 1, ("lqr",))
    with pytest.raises(ValueError, match="pushes must be an integer >= 1"):
        run_campaign("justin", 0)
    with pytest.raises(ValueError, match="pushes must be a number of pushes to draw or a non-empty sequence"):
        run_campaign("justin", ["push"])
    with pytest.raises(ValueError, match="workers must be an integer >= 1"):
        run_campaign("justin", 1, workers=0)
    with pytest.raises(ValueError, match="scheduler must be None"):
        run_campaign("justin", 2, scheduler="dask please", progress=False)
    (tmp_path / "bad.jsonl").write_text('{"campaign": "x"}\n{"also": "bad"}\n')
    with pytest.raises(ValueError, match=r"bad.jsonl, line 1: not a campaign record \(outcome record: no field"):
        run_campaign("justin", 1, jsonl=tmp_path / "bad.jsonl")
    with pytest.raises(ValueError, match="has no stable description: pass key="):
        campaign_key("justin", 1.0, justin_stack, viewer=object())
