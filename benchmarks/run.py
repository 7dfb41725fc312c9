"""The benchmark harness behind `make bench`: every benchmark in one process on one machine; writes
docs/benchmarks.md, docs/img/benchmarks.png and benchmarks/results.json."""

from __future__ import annotations

import datetime
import importlib
import importlib.metadata as md
import json
import platform
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))

import bench_cold  # noqa: E402
import bench_externals  # noqa: E402
import bench_ik  # noqa: E402
import bench_pairs  # noqa: E402
import bench_robots  # noqa: E402
import bench_sim  # noqa: E402
import bench_tick  # noqa: E402
import bench_tsid  # noqa: E402
import profile_tick  # noqa: E402

import wbc  # noqa: E402


def cpu() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def versions() -> dict[str, str]:
    out = {"python": platform.python_version()}
    for dist in ("pin", "coal", "proxsuite", "daqp", "qpsolvers", "numpy", "numba", "placo", "meshcat"):
        try:
            out[dist] = md.version(dist)
        except md.PackageNotFoundError:
            out[dist] = "not installed"
    return out


def main(argv: list[str] | None = None) -> None:
    """All benchmarks; ``--only robots`` (the real robots), ``--only externals`` (the pair phase
    with external capsules), ``--only ik`` (the velocity mode against mink and pink) or ``--only
    placo_robots`` (TALOS and G1 against placo), ``--only humanoid`` (standing G1 against placo) or
    ``--only tsid`` (the collision-free problem against TSID, in its own venv) reruns that section
    alone into the last results (the figure, drawn from the other sections, is left as it is)."""
    argv = sys.argv[1:] if argv is None else argv
    if argv[:1] == ["--only"]:
        if len(argv) != 2 or argv[1] not in ONLY:
            raise SystemExit(f"usage: run.py [--only {{{','.join(ONLY)}}}], got {argv}")
        name, bench = argv[1], importlib.import_module(ONLY[argv[1]])
        results = json.loads((HERE / "results.json").read_text())
        results[name] = bench.run()
        results[f"{name}_date"] = datetime.datetime.now().isoformat(timespec="seconds")
        print(bench.report(results[name]), flush=True)
        write(results, figure=False)
        return
    robot = wbc.robots.load("justin")
    results: dict = {"date": datetime.datetime.now().isoformat(timespec="seconds"), "cpu": cpu(),
                     "cores": __import__("os").cpu_count(), "versions": versions()}
    results["cold_start"] = bench_cold.run()
    print(bench_cold.report(results["cold_start"]), flush=True)
    states = {mode: bench_tick.trajectory(robot, mode) for mode in ("sum", "qp")}
    results["tick"] = {mode: bench_tick.run(mode, states=states[mode]) for mode in ("sum", "qp")}
    for mode in ("sum", "qp"):
        print(bench_tick.report(results["tick"][mode]), flush=True)
    try:
        import bench_compare
    except ImportError as exc:  # placo is in the dev extra; without it there is no peer to compare
        results["compare"] = {"error": f"placo benchmark unavailable: {exc}"}
        print(results["compare"]["error"])
    else:
        results["compare"] = bench_compare.run(states["sum"])
        print(bench_compare.report(results["compare"]), flush=True)
    if "controllers" in results["compare"]:  # placo is there
        bench_placo_robots = importlib.import_module("bench_placo_robots")
        results["placo_robots"] = bench_placo_robots.run()
        print(bench_placo_robots.report(results["placo_robots"]), flush=True)
        bench_humanoid = importlib.import_module("bench_humanoid")
        results["humanoid"] = bench_humanoid.run()
        print(bench_humanoid.report(results["humanoid"]), flush=True)
    try:
        results["tsid"] = bench_tsid.run(states["sum"])
    except bench_tsid.TsidUnavailable as exc:  # its venv comes from PyPI: no network or no python3, no peer
        results["tsid"] = {"error": f"TSID benchmark unavailable: {exc}"}
        print(results["tsid"]["error"], flush=True)
    else:
        print(bench_tsid.report(results["tsid"]), flush=True)
    results["profile"] = {mode: profile_tick.run(states[mode], mode) for mode in ("sum", "qp")}
    for mode in ("sum", "qp"):
        print(profile_tick.report(results["profile"][mode]), flush=True)
    results["pairs"] = bench_pairs.run()
    print(bench_pairs.report(results["pairs"]), flush=True)
    results["externals"] = bench_externals.run()
    print(bench_externals.report(results["externals"]), flush=True)
    try:
        results["ik"] = bench_ik.run()
    except ImportError as exc:  # mink and pin-pink are in the dev extra
        print(f"ik benchmark unavailable: {exc}")
    else:
        print(bench_ik.report(results["ik"]), flush=True)
    results["simulator"] = bench_sim.run()
    print(bench_sim.report(results["simulator"]), flush=True)
    results["robots"] = bench_robots.run()
    print(bench_robots.report(results["robots"]), flush=True)
    write(results)


#: the sections ``--only`` reruns alone: their module (run() and report())
ONLY = {"robots": "bench_robots", "externals": "bench_externals", "ik": "bench_ik",
        "placo_robots": "bench_placo_robots", "tsid": "bench_tsid", "humanoid": "bench_humanoid"}


def write(results: dict, figure: bool = True) -> None:
    """results.json, docs/benchmarks.md and (figure) the figure from the results."""
    (HERE / "results.json").write_text(json.dumps(results, indent=2))
    if figure:
        plot(results, ROOT / "docs" / "img" / "benchmarks.png")
    (ROOT / "docs" / "benchmarks.md").write_text(markdown(results))
    print("wrote benchmarks/results.json, docs/benchmarks.md" + (", docs/img/benchmarks.png" if figure else ""))


def plot(res: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    path.parent.mkdir(parents=True, exist_ok=True)
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4))
    names, med, p99, p999 = [], [], [], []
    ctrls = res.get("compare", {}).get("controllers", {})
    for label, key in (("wbc sum", "sum"), ("wbc qp\nProxQP", "qp_proxqp"), ("wbc qp\nDAQP", "qp_daqp"),
                       ("placo", "placo"), ("placo\nactuated torso_4", "placo_free")):
        r = ctrls.get(key, {})
        if "median_us" in r:
            names.append(label)
            med.append(r["median_us"])
            p99.append(r["p99_us"])
            p999.append(r["p999_us"])
    x = range(len(names))
    a.bar([i - 0.25 for i in x], med, 0.25, label="median")
    a.bar(x, p99, 0.25, label="p99")
    a.bar([i + 0.25 for i in x], p999, 0.25, label="p99.9")
    a.axhline(1000, color="k", ls="--", lw=1, label="1 kHz budget")
    a.set_xticks(list(x), names)
    a.set_yscale("log")
    a.set_ylabel("control tick (us)")
    a.set_title("tick along the experiments (Justin), interleaved")
    a.legend(fontsize=8)
    pairs = [r["pairs"] for r in res["pairs"]]
    for backend in ("analytic", "coal"):
        b.loglog(pairs, [r[backend]["median_us"] for r in res["pairs"]], "o-", label=backend)
    b.set_xlabel("pairs")
    b.set_ylabel("all pairs with Jacobians (us)")
    b.set_title("pair evaluation: Justin, 16/32/64 segments")
    b.grid(alpha=0.3, which="both")
    b.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def met(ok: bool) -> str:
    return "met" if ok else "not met"


def markdown(res: dict) -> str:
    t, cmp_ = res["tick"], res.get("compare", {})
    v, cold = res["versions"], res["cold_start"]
    lines = ["# Benchmarks", "",
             f"Measured by `make bench` on {res['date']}: {res['cpu']}, {res['cores']} cores; Python {v['python']}, "
             + ", ".join(f"{k} {val}" for k, val in v.items() if k != "python") + ".",
             "All figures come from one process run. These machines are shared and noisy: compare ratios within "
             "one run (the interleaved table), not across runs.", "",
             "![benchmarks](img/benchmarks.png)", "",
             "## Control tick against placo, interleaved", "",
             "`ctrl.compute(q, v, t)` on Justin with gravity, two TCP impedances, posture and skeleton avoidance "
             "(and in qp mode torque and joint limits), against placo's `DynamicsSolver` on the same problem "
             "(`benchmarks/bench_placo.py` gives every setting: the same URDF, the same 8 capsules and 19 pairs, "
             "two frame tasks, a joint posture task, torque limits, hard self-collision with trigger 0.30 m). "
             "The states are every 5th tick of experiments 1 and 2; the controllers run in alternating rounds "
             "(`benchmarks/bench_compare.py`).", ""]
    if "controllers" in cmp_:
        from bench_compare import LABELS

        lines += [f"Our QP is solved on {100 * cmp_['solved_share']:.0f} % of these states; on the others the "
                  "summation torque meets every row and the solver is skipped.", "",
                  "The rows \"moving targets\" set both TCP targets every tick (a 5 cm circle at 0.5 Hz), on "
                  "both sides; their ratio is to placo with moving targets.", "",
                  "| controller | median (us) | p99 (us) | p99.9 (us) | / placo actuated torso_4 (median, p99) "
                  "| / placo coupled (median) |", "|---|---|---|---|---|---|"]
        for name, r in cmp_["controllers"].items():
            f, c = r["ratio_placo_moving" if "moving" in name else "ratio_placo_free"], r["ratio_placo"]
            lines.append(f"| {LABELS[name].strip()} | {r['median_us']:.1f} | {r['p99_us']:.1f} | {r['p999_us']:.1f} "
                         f"| {f['median_us']:.2f}, {f['p99_us']:.2f} | {c['median_us']:.2f} |")
        ctr = cmp_["controllers"]
        s_ratio = ctr["sum"]["ratio_placo_free"]["median_us"]
        q_ratio = ctr["qp_proxqp"]["ratio_placo_free"]
        lines += ["", "**Targets** (against placo with torso_4 actuated, the faster placo): sum-mode median at most "
                  f"0.75x: {s_ratio:.2f}x, {met(s_ratio <= 0.75)}; qp-mode median and p99 at most 1.0x: "
                  f"{q_ratio['median_us']:.2f}x and {q_ratio['p99_us']:.2f}x, "
                  f"{met(q_ratio['median_us'] <= 1.0 and q_ratio['p99_us'] <= 1.0)}; over the solved ticks: "
                  f"{ctr['qp_proxqp_solved']['ratio_placo_free']['median_us']:.2f}x (ProxQP), "
                  f"{ctr['qp_daqp_solved']['ratio_placo_free']['median_us']:.2f}x (DAQP), at most 1.3x: "
                  f"{met(ctr['qp_proxqp_solved']['ratio_placo_free']['median_us'] <= 1.3)}. With moving targets: "
                  f"sum {ctr['sum_moving']['ratio_placo_moving']['median_us']:.2f}x, qp "
                  f"{ctr['qp_moving']['ratio_placo_moving']['median_us']:.2f}x (median), "
                  f"{ctr['qp_moving']['ratio_placo_moving']['p99_us']:.2f}x (p99).", "",
                  "Who answered our QPs over the rounds (the active-set guesses, ProxQP, DAQP): "
                  + "; ".join(f"{LABELS[k].strip()}: {v}" for k, v in cmp_.get("answered", {}).items()) + "."]
    else:
        lines += [cmp_.get("error", "")]
    pr = res.get("placo_robots")
    if pr:
        lines += ["", "## TALOS and G1 against placo, interleaved", "",
                  "The same reduced model on both sides (the joints our specs lock made fixed in the URDF placo "
                  "loads), the same capsules and pairs, two TCP frame tasks at their neutral poses, a weak posture, "
                  "torque, joint and velocity limits, hard self-collision with the robot's d_start; ours is "
                  "`wbc.scenarios.arm_stack` (`benchmarks/bench_placo_robots.py`). The states are every 4th tick of "
                  "the robot's `arm_push` in sum mode."
                  + (f" Measured {res['placo_robots_date']} by `python benchmarks/run.py --only placo_robots`."
                     if "placo_robots_date" in res else ""), "",
                  "| robot | controller | median (us) | p99 (us) | / placo (median, p99) |", "|---|---|---|---|---|"]
        for r in pr:
            for k, c in r["controllers"].items():
                f = c["ratio_placo"]
                lines.append(f"| {r['robot']} ({r['pairs']} pairs) | {k} | {c['median_us']:.1f} | {c['p99_us']:.1f} "
                             f"| {f['median_us']:.2f}, {f['p99_us']:.2f} |")
        goal = "; ".join(f"{r['robot']} {r['controllers']['qp']['ratio_placo']['median_us']:.2f}x "
                         f"({met(r['controllers']['qp']['ratio_placo']['median_us'] <= 0.8)}), QP solved on "
                         f"{100 * r['solved_share']:.0f} % of the states, answered by {r['answered']}" for r in pr)
        lines += ["", f"**Target** qp-mode median at most 0.8x placo's: {goal}."]
    hm = res.get("humanoid")
    if hm:
        lines += ["", "## A standing humanoid against placo, interleaved", "",
                  f"G1 on a free base (`{hm['robot']}`, nv {hm['nv']}, {hm['pairs']} pairs): both feet in contact, "
                  "the centre of mass, the trunk's orientation, both hands, the posture, torque and joint limits, "
                  "and self-collision over the same capsules (placo's hard constraint; ours the skeleton); ours is "
                  "`wbc.scenarios.humanoid_stack` (`benchmarks/bench_humanoid.py`). The states are every 4th tick "
                  "of a `stand_push` run in MuJoCo (sum mode). `placo_free` is placo without its self-collision "
                  "constraint." + (f" Measured {res['humanoid_date']} by `python benchmarks/run.py --only humanoid`."
                                   if "humanoid_date" in res else ""), "",
                  "| controller | median (us) | p99 (us) | / placo (median, p99) | ticks over 1 ms |",
                  "|---|---|---|---|---|"]
        for k, c in hm["controllers"].items():
            f = c["ratio_placo"]
            lines.append(f"| {k} | {c['median_us']:.1f} | {c['p99_us']:.1f} | {f['median_us']:.2f}, "
                         f"{f['p99_us']:.2f} | {hm['over_1ms'][k]} |")
        q = hm["controllers"]["qp"]["ratio_placo"]["median_us"]
        lines += ["", f"placo's solve failed on {hm['placo_failures']} of the {hm['states']} states (its hard "
                  f"self-collision constraint); our QPs were answered by {hm['answered']}. **Target** qp-mode median "
                  f"at most 1.0x placo's: {q:.2f}x ({met(q <= 1.0)})."]
    if "tsid" in res:
        lines += tsid_markdown(res["tsid"], res.get("tsid_date", res["date"]))
    lines += ["", "## Control tick along each mode's own trajectories", "",
              "One after the other, not interleaved; each mode replays the experiments simulated in that mode.", "",
              "| mode | median (us) | p99 (us) | p99.9 (us) | ticks | active pairs (mean, max) |",
              "|---|---|---|---|---|---|"]
    for mode in ("sum", "qp"):
        r = t[mode]
        lines.append(f"| {mode} | {r['median_us']:.1f} | {r['p99_us']:.1f} | {r['p999_us']:.1f} | {r['n']} "
                     f"| {r['mean_active_pairs']:.1f}, {r['max_active_pairs']} |")
    c, w = cold["cold"], cold["warm"]
    lines += ["", "## Cold start", "",
              "A fresh process with an empty numba cache (as on a fresh clone), then the same with the cache that "
              f"run left; median and max over {cold['repeat']} fresh caches (`benchmarks/bench_cold.py`). The "
              "first qp controller is built after the sum controller, in the same process (it shares the "
              "State's and the tasks' kernels); the last column builds a qp controller alone.", "",
              "| | import wbc (s) | first sum-mode controller (s) | then the first qp-mode controller (s) "
              "| a qp-mode controller alone (s) |",
              "|---|---|---|---|---|",
              f"| empty cache | {c['import_s']['median']:.2f} | {c['sum_s']['median']:.2f} "
              f"(max {c['sum_s']['max']:.2f}) | {c['qp_s']['median']:.2f} (max {c['qp_s']['max']:.2f}) "
              f"| {c['qp_only_s']['median']:.2f} (max {c['qp_only_s']['max']:.2f}) |",
              f"| numba's cache | {w['import_s']['median']:.2f} | {w['sum_s']['median']:.2f} "
              f"| {w['qp_s']['median']:.2f} | |",
              "", "**Target** at most 5 s each on an empty cache: the first sum-mode controller "
              f"{met(c['sum_s']['median'] <= 5)}; the first qp-mode controller after it "
              f"{met(c['qp_s']['median'] <= 5)}; a qp-mode controller alone in a fresh process "
              f"{met(c['qp_only_s']['median'] <= 5)}."]
    for mode in ("sum", "qp"):
        prof = res["profile"][mode]
        lines += ["", f"### Where the {mode}-mode tick goes", "", "| call | median (us) | share |", "|---|---|---|"]
        for k, x in prof.items():
            if k != "mode":
                lines.append(f"| {k} | {x:.1f} | {100 * x / prof['total']:.0f} % |")
    lines += ["", "## Pair evaluation alone", "",
              "Every pair's witness points, distance, normal and both 3 x nv Jacobians; random configurations.", "",
              "| skeleton | segments | pairs | analytic (us) | ns/pair | coal (us) | ns/pair | coal / analytic |",
              "|---|---|---|---|---|---|---|---|"]
    for r in res["pairs"]:
        a, c = r["analytic"], r["coal"]
        lines.append(f"| {r['robot']} | {r['segments']} | {r['pairs']} | {a['median_us']:.1f} | {a['ns_per_pair']:.0f} "
                     f"| {c['median_us']:.1f} | {c['ns_per_pair']:.0f} | {r['ratio_coal_over_analytic']:.1f} |")
    if "externals" in res:
        lines += externals_markdown(res["externals"], res.get("externals_date", res["date"]))
    if "ik" in res:
        lines += ik_markdown(res["ik"], res.get("ik_date", res["date"]))
    lines += ["", "## Simulator real-time factor at 1 kHz", "",
              "| mode | experiment 1 | experiment 2 |", "|---|---|---|"]
    for mode, exps in res["simulator"].items():
        lines.append(f"| {mode} | {exps['experiment1']['rtf']:.2f} | {exps['experiment2']['rtf']:.2f} |")
    if "robots" in res:
        lines += ["", "## The shipped robots", "",
                  f"Measured {res.get('robots_date', res['date'])} (`benchmarks/bench_robots.py`). Per robot: the "
                  "skeleton `wbc skeleton` generated (Justin's is the paper's, by hand), the smallest share of its "
                  "mesh vertices inside the capsules (neutral and two random configurations), and the push "
                  "scenario `wbc.scenarios.arm_push` (a hand drags the right TCP through the left arm, then into "
                  "the torso): its smallest clearance over all pairs, the smallest between the pushed arm and the "
                  "rest of the robot, and the control tick replayed along it, each mode along its own run, one "
                  "after the other.", "",
                  "| robot | nv | segments | pairs | enclosed | min clearance sum / qp (m) "
                  "| pushed arm to the rest, sum / qp (m) | sum median, p99 (us) "
                  "| qp median, p99 (us) | pairs within d_start (mean, qp run) |",
                  "|---|---|---|---|---|---|---|---|---|---|"]
        for r in res["robots"]:
            enc = f"{100 * r['worst_enclosure']:.2f} %" if "worst_enclosure" in r else "by hand"
            lines.append(f"| {r['robot']} | {r['nv']} | {r['segments']} | {r['pairs']} | {enc} "
                         f"| {r['sum']['min_clearance']:.3f} / {r['qp']['min_clearance']:.3f} "
                         f"| {r['sum']['pushed_arm_clearance']:.3f} / {r['qp']['pushed_arm_clearance']:.3f} "
                         f"| {r['sum']['median_us']:.1f}, {r['sum']['p99_us']:.1f} "
                         f"| {r['qp']['median_us']:.1f}, {r['qp']['p99_us']:.1f} | {r['qp']['active_pairs']:.1f} |")
    lines += ["", "Raw numbers: `benchmarks/results.json`.", ""]
    return "\n".join(lines)


def tsid_markdown(ts: dict, date: str) -> list[str]:
    """The section on the collision-free problem against TSID (:mod:`bench_tsid`)."""
    lines = ["", "## Against TSID on the collision-free problem, interleaved", ""]
    if "error" in ts:
        return lines + [ts["error"]]
    v, c, r, d = ts["tsid"]["versions"], ts["controllers"], ts["ratio"], ts["torque_difference"]
    lines += [f"Measured {date} (`benchmarks/bench_tsid.py`; alone: `python benchmarks/run.py --only tsid`). "
              f"TSID {v['tsid']} (pinocchio {v['pin']}, eiquadprog {v['eiquadprog']}) from PyPI in its own venv "
              "(`build/tsid-venv`, built when missing), its `InverseDynamicsFormulationAccForce` solved by "
              "`SolverHQuadProgFast` in a worker process that times itself (`computeProblemData`, the solve, "
              "`getActuatorForces`) and answers over pipes; ours is `justin_stack(robot, \"qp\")` without the "
              "skeleton avoidance, on the same 18-joint model (torso_4 actuated, no pairs). The same TCP targets "
              "and posture reference, our gains converted to TSID's acceleration gains with the neutral "
              "posture's inertias, the same torque, joint position and speed limits; the module docstring "
              "gives every correspondence and difference. Our tick and TSID's alternate in "
              f"{ts['rounds']} rounds on {ts['states']} states of the experiments (sum mode); our QP is "
              f"solved on {100 * ts['solved_share']:.1f} % of them, TSID's on all.", "",
              "| controller | median (us) | p99 (us) | p99.9 (us) |", "|---|---|---|---|"]
    for name, label in (("ours", "wbc, qp mode, no collision rows"), ("tsid", "TSID (its own time)"),
                        ("tsid_round_trip", "TSID with the pipe round trip (not compared)")):
        x = c[name]
        lines.append(f"| {label} | {x['median_us']:.1f} | {x['p99_us']:.1f} | {x['p999_us']:.1f} |")
    lines += ["", f"**Target** our median at most {bench_tsid.TARGET}x TSID's: {r['median_us']:.2f}x, "
              f"{met(ts['target_met'])} (p99 {r['p99_us']:.2f}x).", "",
              f"Torques on every state: the largest |tau| / limit is {ts['max_torque_share']['ours']:.2f} (ours) and "
              f"{ts['max_torque_share']['tsid']:.2f} (TSID), TSID's solver failed {ts['tsid_failures']} times; "
              f"|tau_ours - tau_TSID| has median {d['median_nm']:.1f} N m ({100 * d['median_relative']:.0f} % of "
              f"|tau_ours|), max {d['max_nm']:.1f} N m: the formulations differ (an acceleration least-squares "
              "against the torque nearest the summation torque), so the torques are not expected to agree."]
    return lines


def externals_markdown(ext: list[dict], date: str) -> list[str]:
    """The section on the pair phase with external capsules (:mod:`bench_externals`)."""
    goal = bench_externals.GOAL_US
    label = bench_externals.label
    lines = ["", "## Pair phase with external capsules", "",
             f"Measured {date} by `python benchmarks/run.py --only externals` (`benchmarks/bench_externals.py`). "
             "Scene A: Justin, a standing person of 10 capsules (head, torso, shoulders, hips, and per arm upper "
             "arm, forearm, hand) 1.0 m in front of its torso axis, the right hand reaching above Justin's left "
             "hand, and 6 static capsules (a table top of 3, a wall of 2, a shelf post). Scene B: a synthetic "
             "robot of 64 segments (4 chains of 16 revolute joints, links 0.08 m, radius 0.025 m; pairs: all "
             "minus chain neighbours) with 20 capsules spread through its workspace. In scenes A and B every "
             f"pair's d_start, and Jacobian cut-off, is {bench_externals.D_START:.2f} m. Scene \"B, generated "
             "d_start\": the same robot and capsules, the robot's own pairs at "
             f"{bench_externals.D_START_GENERATED:.2f} m (what `wbc skeleton` writes for the shipped robots, "
             f"`robots/*/robot.toml`), the external pairs at {bench_externals.D_START:.2f} m "
             "(`PairEvaluator.config.jacobian_cutoff` "
             "per pair). Random configurations within the limits, a new one every call (so the pairs within "
             "their cut-off change far more from call to call than along a trajectory); before every call each "
             "moving external is displaced by up to 5 mm (`External.set` with velocities), outside the timed "
             "region with pinocchio's `computeJointJacobians` and coal's `updateGeometryPlacements`. The analytic "
             "pair phase is `PairEvaluator.evaluate_kinematics(X, J)` (segment end points, closest points of "
             "every pair, Jacobians of the pairs within their cut-off); coal is `pin.computeDistances` alone on "
             "the same capsules (distances and witness points only: no Jacobians, and not the Python loop that "
             "reads its results, which dominates the coal backend in the table above). Both in the same loop, "
             "in alternating order; the stages after them in the same loop, in rotating order.", "",
             "| scene | segments (robot + externals) | pairs (robot + external) | d_start robot / external (m) "
             "| within cut-off, mean (robot + external) | analytic median, p99 (us) | ns/pair "
             "| coal computeDistances median, p99 (us) | ns/pair | coal / analytic |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for r in ext:
        a, c = r["analytic"], r["coal"]
        d_ext = ", ".join(f"{x:.2f}" for x in r["d_start_external"])
        lines.append(f"| {r['scene']} | {r['segments']} ({r['robot_segments']} + {r['externals']}) | {r['pairs']} "
                     f"({r['robot_pairs']} + {r['external_pairs']}) | {r['d_start_robot']:.2f} / {d_ext} "
                     f"| {r['active_mean']:.1f} ({r['active_robot_mean']:.1f} + {r['active_external_mean']:.1f}) "
                     f"| {a['median_us']:.1f}, {a['p99_us']:.1f} | {a['ns_per_pair']:.0f} | {c['median_us']:.1f}, "
                     f"{c['p99_us']:.1f} | {c['ns_per_pair']:.0f} | {r['ratio_coal_over_analytic']:.2f} |")
    lines += ["", "Along a trajectory, as a 1 kHz control loop sees the pair phase (`along_trajectory`: every "
              "joint on a 0.3-0.7 Hz sinusoid of 0.3 of its range, every moving external swaying by up to 0.15 m "
              "at 0.5 Hz, 3000 ticks one after the other, analytic and coal alternating):", "",
              "| scene | within cut-off, mean | analytic median, p99 (us) | coal computeDistances median, p99 (us) |",
              "|---|---|---|---|"]
    for r in ext:
        tr = r["trajectory"]
        lines.append(f"| {r['scene']} | {tr['active_mean']:.1f} | {tr['analytic']['median_us']:.1f}, "
                     f"{tr['analytic']['p99_us']:.1f} | {tr['coal']['median_us']:.1f}, {tr['coal']['p99_us']:.1f} |")
    lines += ["", f"**Goal** pair phase ≤ {goal:.0f} µs median: "
              + "; ".join(f"scene {label(r)} {r['analytic']['median_us']:.1f} µs at random configurations, "
                          f"{met(r['goal_met'])}, {r['trajectory']['analytic']['median_us']:.1f} µs along the "
                          f"trajectory, {met(r['trajectory_goal_met'])}" for r in ext)
              + ".", "",
              "### Where the analytic pair phase goes", "",
              "Each stage of the kernel (`wbc.collision.kernels`: one clamped pass for the closest points of "
              "non-parallel segments, Jacobians over each joint's support columns only) alone through a small "
              "compiled wrapper, after the whole call on the same inputs: the closest points with the broadphase "
              "(`PairEvaluator(broadphase=True)`, the default: a pair whose bounding spheres are beyond its "
              "cut-off is certified without its exact distance, docs/theory.md) and without it. The Jacobian stage "
              "alone finds the pairs within their cut-off already marked (`filled`), so it does not zero the "
              "rows of the pairs that left their cut-off since the previous call; the whole call does.", "",
              "| stage | " + " | ".join(f"scene {label(r)} median, p99 (us)" for r in ext) + " |",
              "|---|" + "---|" * len(ext)]
    rows = [("endpoints", "segment end points (`segment_endpoints`)"),
            ("closest", "closest points, with the broadphase (`closest_all`)"),
            ("closest_full", "closest points of every pair, without the broadphase"),
            ("jacobians", "collision-point Jacobians (`pair_jacobians`)")]
    for key, name in rows:
        lines.append(f"| {name} | " + " | ".join(f"{r[key]['median_us']:.1f}, {r[key]['p99_us']:.1f}" for r in ext)
                     + " |")
    lines.append("| the whole call (`evaluate_kinematics`) | "
                 + " | ".join(f"{r['analytic']['median_us']:.1f}, {r['analytic']['p99_us']:.1f}" for r in ext) + " |")
    lines += ["", "The broadphase leaves, on average, "
              + "; ".join(f"{r['cull_exact_mean']:.0f} of {r['pairs']} pairs exact in scene {label(r)}" for r in ext)
              + ". Checks in the same run: coal and the kernel agree on every clearance to "
              + f"{max(r['max_clearance_diff_m'] for r in ext):.1e} m, the kernel's support-only Jacobians agree "
              + "with dense ones (every coupling triplet, `point_jacobian`) on every entry to "
              + f"{max(r['dense_jacobian_diff'] for r in ext):.1e}, and no certified pair's bound exceeds coal's "
              + f"clearance by more than {max(r['cull_bound_excess_m'] for r in ext):.1e} m."]
    missed = [r for r in ext if not r["goal_met"]]
    if missed:
        parts = []
        for r in missed:
            w = {k: r[k]["median_us"] for k in ("analytic", "endpoints", "closest", "jacobians", "closest_full")}
            parts.append(f"scene {label(r)}: the closest points of its {r['pairs']} pairs take {w['closest']:.0f} us "
                         f"({w['closest_full']:.0f} us without the broadphase), the Jacobians of the "
                         f"{r['active_mean']:.0f} pairs within their cut-off ({r['active_robot_mean']:.0f} of them the "
                         f"robot's own) {w['jacobians']:.0f} us, and "
                         f"{w['analytic'] - w['endpoints'] - w['closest'] - w['jacobians']:.0f} us of the "
                         f"{w['analytic']:.0f} us call are in no stage timed alone")
        mb = missed[0]["pairs"] * 3 * missed[0]["nv"] * 8 / 1e6
        lines += ["", "**Reading**: " + "; ".join(parts) + ". That remainder is not measured further; it includes the "
                  "zeroing of the pairs that left their cut-off since the previous (unrelated) configuration, and "
                  f"likely cache misses (Ja and Jb are {mb:.1f} MB each, pairs x 3 x nv, and coal ran just before "
                  "half the calls)."]
    return lines


def ik_markdown(ik: list[dict], date: str) -> list[str]:
    """The section on the velocity (IK) mode against mink and pink (:mod:`bench_ik`)."""
    b = bench_ik
    v = ik[0]["versions"]
    lines = ["", "## Velocity (IK) mode against mink and pink", "",
             f"Measured {date} by `python benchmarks/run.py --only ik` (`benchmarks/bench_ik.py`), mink "
             f"{v['mink']} (MuJoCo {v['mujoco']}) and pink {v['pin-pink']} (pinocchio {v['pin']}, coal {v['coal']}), "
             f"both with {ik[0]['solver'].upper()} through qpsolvers {v['qpsolvers']}; ours is "
             "`wbc.kinematic.KinematicController(mode=\"qp\")` with a `SkeletonDamper` (ProxQP "
             f"{v['proxsuite']}). The same problem for all: at dt = {1e3 * b.DT:.0f} ms for {b.DURATION:.0f} s, "
             f"both TCP frame tasks (position cost {b.POSITION_COST:g}, orientation cost {b.ORIENTATION_COST:g}), "
             "the left target holding the left TCP's neutral pose, the right target moving (minimum jerk, 2 s "
             f"out, 2 s back) from its neutral position through the left arm to {b.PAST:.2f} m past the left TCP; "
             f"a posture task towards the neutral posture (cost {b.POSTURE_COST:g}); joint position limits (gain "
             f"{b.LIMIT_GAIN:g} on the distance to the limit per tick) and the URDF's velocity limits "
             "(the costs as mink and pink define them, |cost (J v - gain e)|^2; ours takes weights of "
             "(A v - gain e)^T W (A v - gain e), so it gets the squared costs, "
             f"{b.POSITION_COST ** 2:g}, {b.ORIENTATION_COST ** 2:g} and {b.POSTURE_COST ** 2:g}); "
             f"self-collision avoidance on the skeleton's own capsules and pairs, d_s = {b.D_SECURITY:.2f} m, "
             f"d_i = {b.D_INFLUENCE:.2f} m, xi = {b.XI:g} m/s. The integration is kinematic, each library's "
             "own. The libraries run tick by tick in one loop, in rotating order, each on its own state, "
             f"{ik[0]['passes']} passes of the trajectory on fresh solvers (the tick times pooled, "
             f"{ik[0]['passes'] * ik[0]['ticks']} per library and robot; the motion figures are the first pass's, "
             "which the others repeat to "
             f"{max(x.get('repeat_q_diff', 0.0) for r in ik for x in r['libraries'].values()):.0e} rad); a tick "
             "is what a user's loop costs: setting the moving target, the solve and the integration with the "
             "next kinematics update (mink and pink: `solve_ik` then `configuration.integrate_inplace`; ours: "
             "`ctrl.compute` then `robot.integrate`). After every tick, outside the timed region, every "
             "library's configuration is mapped to wbc's independent joints and measured by the same code "
             "(`PairEvaluator.evaluate` for the clearances, pinocchio for the TCPs). A failed tick is a solve "
             "that raised (infeasible QP) or returned NaN; the robot then holds still for that tick.", "",
             "How each library's constraint is formulated:", "",
             "- **ours** (`SkeletonDamper`): for each pair within d_i, the velocity damper "
             "d' >= -xi (d - d_s) / (d_i - d_s) as a row of the velocity QP, all rows relaxed by one slack "
             "variable (cost 1e4) so the QP stays feasible, at most the 24 closest pairs; a tick whose "
             "least-squares velocity meets every row and bound solves no QP; on the others the active sets of the two "
             "previous ticks (or the rows the least-squares velocity violates) are tried first, solved exactly, "
             "repaired at most 16 times all at once and 16 times one constraint at a time, and kept only if they "
             "pass the KKT conditions (`wbc.qp.active_set`); a problem ProxQP then does not solve "
             "within its iteration cap goes to DAQP, then to ProxQP's last iterate, and only then to the "
             "least-squares answer clipped to the limits (\"fallback\").",
             "- **mink** (`CollisionAvoidanceLimit`): for each pair within its detection distance d_i, "
             "-n^T J dq <= k (d - d_s) / dt on the tick's displacement dq = v dt, i.e. "
             "d' >= -(k / dt^2) (d - d_s), a hard constraint; below d_s the bound is 0 (d may not shrink). "
             f"k = xi dt^2 / (d_i - d_s) = {b.mink_gain():.2e} gives the damper's slope "
             f"({b.pink_gain():.2f} 1/s); \"mink (gain 0.5)\" is k = xi as the issue states it, which at 1 ms "
             "allows 500 (d - d_s) per tick, i.e. no damping before d_s. MuJoCo capsule geoms (one per "
             "segment, placed as `wbc.sim.mujoco_plant` places them), the geom pairs set to exactly the "
             "skeleton's pairs (mink's own filter drops welded and parent-child bodies and contype-0 geoms).",
             "- **pink** (`SelfCollisionBarrier`): the control barrier d' >= -g (d - d_s) on every pair, "
             f"always (no influence distance), hard; g = xi / (d_i - d_s) = {b.pink_gain():.2f} 1/s, the "
             "damper's slope; the barrier's safe-displacement cost is off (gain 0) so that the cost is the "
             "tasks'. coal capsules in a pinocchio GeometryModel (the coal backend's of `PairEvaluator`); the "
             "barrier loops over every pair in Python each tick.",
             "- Justin's torso_4 = -(torso_2 + torso_3): mink and pink get the model's 18 joints and the "
             "coupling as an equality written as two inequalities (residual corrected within one tick); the "
             "joints MuJoCo has and wbc's model locks (TALOS's legs, head and grippers, the Panda fingers) are "
             "held at their spec values the same way in mink. Their posture tasks cover the model's joints "
             "(torso_4 included), ours the independent ones.", "",
             "Each library's own capsule distances agree with wbc's at the neutral posture to "
             f"{max(max(r['capsule_check_m'].values()) for r in ik):.0e} m.", "",
             "| robot (pairs) | library | tick median, p99 (us) | min clearance (m) | right TCP error mean, max (m) "
             "| left TCP error max (m) | failed ticks | fallback / slack ticks (ours) | joint limits exceeded |",
             "|---|---|---|---|---|---|---|---|---|"]
    for r in ik:
        for lib, x in r["libraries"].items():
            head = f"{r['robot']} ({r['pairs']})"
            if "error" in x:
                lines.append(f"| {head} | {lib} | {x['error']} | | | | | | |")
                continue
            fb = f"{x['fallback_ticks']} / {x['slack_ticks']}" if lib == "wbc" else ""
            lim = f"yes, {x['limit_excess_max']:.1e}" if x["limits_exceeded"] else "no"
            lines.append(f"| {head} | {lib} | {x['median_us']:.0f}, {x['p99_us']:.0f} | {x['min_clearance']:.4f} "
                         f"| {x['right_error_mean']:.4f}, {x['right_error_max']:.4f} | {x['left_error_max']:.4f} "
                         f"| {x['failed_ticks']} | {fb} | {lim} |")
    goal = []
    for r in ik:
        x = r["libraries"]
        if "error" in x.get("wbc", {"error": 1}):
            continue
        ratios = {lib: x["wbc"]["median_us"] / x[lib]["median_us"] for lib in ("mink", "pink")
                  if lib in x and "error" not in x[lib]}
        goal.append(f"{r['robot']}: " + ", ".join(f"{ratio:.2f}x {lib}'s" for lib, ratio in ratios.items())
                    + (" (met)" if ratios.get("mink", 1.0) <= 0.25 else " (not met)"))
    paths = [f"{r['robot']}: {x['paths']['unconstrained']} unconstrained, {x['paths']['active set']} by an "
             f"active set, {x['paths']['solver']} by ProxQP/DAQP" for r in ik
             for x in [r["libraries"].get("wbc", {})] if "paths" in x]
    if paths:
        lines += ["", "How our ticks were answered (the first pass): " + "; ".join(paths) + "."]
    lines += ["", "**Goal** (issue 22) our median tick ≤ 0.25x mink's: " + "; ".join(goal) + "."]
    notes = []
    for r in ik:
        if r["pairs_within_d_s_neutral"]:
            pairs = ", ".join("-".join(p) for p in r["pairs_within_d_s_neutral"])
            notes.append(f"{r['robot']}: {len(r['pairs_within_d_s_neutral'])} pairs start within d_s at the "
                         f"neutral posture ({pairs}; smallest clearance {r['min_clearance_neutral']:.4f} m)")
        for lib, x in r["libraries"].items():
            if "error" not in x and x["min_clearance"] < b.D_SECURITY:
                notes.append(f"{r['robot']}, {lib}: the smallest clearance {x['min_clearance']:.4f} m is pair "
                             f"{'-'.join(x['min_clearance_pair'])} at tick {x['min_clearance_tick']}")
    if notes:
        lines += ["", "Where the clearance went below d_s: " + "; ".join(notes) + "."]
    stuck = [r["robot"] for r in ik if r["libraries"].get("pink", {}).get("failed_ticks", 0) > r["ticks"] // 2]
    if stuck:
        lines += ["", f"pink on {', '.join(stuck)}: its barrier asks a pair that starts within d_s to separate at "
                  "g (d_s - d) per second, which the velocity limits cannot give (the pair's gradient is about "
                  "0.013 m/rad), so the QP is infeasible from the first tick and the robot holds still; its tick "
                  "time there is that of failing solves on barrier rows pink caches while q does not change."]
    return lines


if __name__ == "__main__":
    main()
