"""The report of a push campaign (wbc.sim.campaign_report): the robot x mode table with the pushes
within and beyond the drives apart, the worst runs with their seeds and the code that replays them
(which does replay them), the clearance histograms; and ``wbc campaign`` on the command line."""

import re

import pytest

from wbc import cli
from wbc.sim.campaign import GROUPS, read_outcomes, robot_label, run_campaign, summaries
from wbc.sim.campaign_report import campaign_report, replay_code, table, table_text, worst_runs


@pytest.fixture(scope="module")
def outcomes():
    """Baxter under pushes of 10-200 N (its shoulders give 50 N m: some pushes overpower them) and
    Justin under 40-200 N, both modes, short runs."""
    baxter = run_campaign("baxter", 4, duration=0.6, forces=(10.0, 200.0), workers=1, progress=False)
    return baxter + run_campaign("justin", 2, duration=0.6, workers=1, progress=False)


def test_the_table_keeps_pushes_within_and_beyond_the_drives_apart(outcomes):
    rows = table(outcomes)
    keys = [(r["robot"], r["mode"], r["group"]) for r in rows]
    order = {g: k for k, g in enumerate((*GROUPS, "unrated"))}
    assert keys == sorted(summaries(outcomes), key=lambda k: (k[0], k[1], order[k[2]]))
    assert ("baxter", "sum", "resistible") in keys and ("baxter", "sum", "overpowering") in keys
    assert sum(r["runs"] for r in rows) == len(outcomes) == 12
    text = table_text(outcomes)
    assert text.splitlines()[0].split()[:4] == ["robot", "mode", "pushes", "runs"]
    assert len(text.splitlines()) == 1 + len(rows)


def test_the_report_is_written_with_the_table_figures(outcomes, tmp_path):
    paths = campaign_report(outcomes, tmp_path / "report", worst=3)
    assert paths == {"html": tmp_path / "report" / "report.html", "png": tmp_path / "report" / "clearance.png"}
    assert paths["png"].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    page = paths["html"].read_text()
    assert "data:image/png;base64," in page and "<script" not in page  # self-contained, no viewer
    assert "within the drives (ratio &lt;= 1 at neutral and on the way)" in page
    assert "beyond the drives (ratio &gt; 1 at neutral)" in page and "Outcome.path_ratio" in page
    assert "|J_f^T F|_i + |g_i|" in page  # the rule is stated
    for row in table(outcomes):  # each row's figures are on the page
        cells = f"<td>{row['robot']}</td><td>{row['mode']}</td>"
        assert cells in page
        assert f"<td>{row['worst_clearance']:.3f}</td><td>{row['worst_seed']}</td>" in page
        assert f"<td>{row['speed']:.2f}</td>" in page
    worst = worst_runs(outcomes, 3)
    assert page.count("from wbc.sim.campaign import Push, push_log") == 3
    assert f"<td>{worst[0].push.seed}</td>" in page and f"{worst[0].min_clearance:.4f}" in page
    with pytest.raises(ValueError, match="out_dir must be a folder"):
        campaign_report(outcomes, paths["png"])
    with pytest.raises(ValueError, match="outcomes must be a non-empty sequence"):
        campaign_report([], tmp_path)


def test_the_replay_code_replays_the_worst_run(outcomes, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    worst = worst_runs(outcomes, 1)[0]
    namespace = {}
    exec(replay_code(worst), namespace)
    assert namespace["log"].min_clearance == worst.min_clearance
    assert (tmp_path / f"seed{worst.push.seed}_{worst.mode}.html").stat().st_size > 10_000


def test_wbc_campaign_prints_the_table_resumes_and_writes_the_report(tmp_path, capsys):
    jsonl, report = tmp_path / "c.jsonl", tmp_path / "report"
    argv = ["campaign", "justin", "--n", "2", "--modes", "qp", "--duration", "0.5", "--workers", "1",
            "--jsonl", str(jsonl), "--no-progress"]
    assert cli.main(argv) == 0
    first = capsys.readouterr().out
    assert re.search(r"^justin\s+qp\s+resistible\s+2\s+0\s", first, re.M)
    assert cli.main([*argv, "--report", str(report)]) == 0  # resumed: nothing run again
    out = capsys.readouterr().out
    assert out.startswith(first) and f"wrote {report / 'report.html'}" in out
    assert len(read_outcomes(jsonl)) == 2 and (report / "clearance.png").exists()


@pytest.mark.parametrize("argv, message", [
    (["campaign"], r"^wbc campaign: error: the following arguments are required: robot"),
    (["campaign", "nao"], r"^wbc campaign: error: robot 'nao' is neither a shipped robot"),
    (["campaign", "justin", "--n", "0"], r"^wbc campaign: error: argument --n: must be >= 1, got '0'"),
    (["campaign", "justin", "--modes", "lqr"], r"^wbc campaign: error: argument --modes: invalid choice: 'lqr'"),
    (["campaign", "justin", "--jsonl", "{d}"], r"^wbc campaign: error: --jsonl must be a file to write, got the "
                                               r"folder"),
    (["campaign", "justin", "--report", "{d}/f.txt"], r"^wbc campaign: error: --report must be a folder"),
    (["campaign", "justin", "--scheduler", "cluster"], r"^wbc campaign: error: scheduler must be None \(local "
                                                       r"processes\), 'local'"),
])
def test_a_bad_campaign_input_is_one_line(argv, message, tmp_path, capsys):
    (tmp_path / "f.txt").write_text("x")
    assert cli.main([a.format(d=tmp_path) for a in argv]) == 2
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1 and re.search(message, err), err


def test_a_robot_is_labelled_by_its_name_folder_or_file():
    assert robot_label("justin") == "justin"
    assert robot_label("/specs/tiago_pro/robot.toml") == "tiago_pro"
    assert robot_label("/work/scratch/icub04.toml") == "icub04"  # not "scratch"
