"""The benchmark harness behind `make bench`: every benchmark in one process on one machine; writes
docs/benchmarks.md, docs/img/benchmarks.png and benchmarks/results.json."""

from __future__ import annotations

import datetime
import importlib.metadata as md
import json
import platform
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))

import bench_pairs  # noqa: E402
import bench_sim  # noqa: E402
import bench_tick  # noqa: E402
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
    for dist in ("pin", "coal", "proxsuite", "qpsolvers", "numpy", "numba", "placo", "meshcat"):
        try:
            out[dist] = md.version(dist)
        except md.PackageNotFoundError:
            out[dist] = "not installed"
    return out


def main() -> None:
    robot = wbc.robots.load("justin")
    results: dict = {"date": datetime.datetime.now().isoformat(timespec="seconds"), "cpu": cpu(),
                     "cores": __import__("os").cpu_count(), "versions": versions()}
    states = {mode: bench_tick.trajectory(robot, mode) for mode in ("sum", "qp")}
    results["tick"] = {mode: bench_tick.run(mode, states=states[mode]) for mode in ("sum", "qp")}
    results["tick"]["sum_unfused"] = bench_tick.run("sum", states=states["sum"], fused=False)
    for mode in ("sum", "qp", "sum_unfused"):
        print(bench_tick.report(results["tick"][mode]), flush=True)
    try:
        import bench_placo
    except ImportError as exc:  # placo is in the dev extra; without it there is no peer to compare
        results["placo"] = {"error": f"placo benchmark unavailable: {exc}"}
        print(results["placo"]["error"])
    else:
        results["placo"] = bench_placo.run(states["sum"])
        print(bench_placo.report(results["placo"]), flush=True)
        for mode in ("sum", "qp", "sum_unfused"):
            results["tick"][mode]["ratio_to_placo"] = (results["tick"][mode]["median_us"]
                                                       / results["placo"]["median_us"])
    results["profile"] = {mode: profile_tick.run(states[mode], mode) for mode in ("sum", "qp")}
    for mode in ("sum", "qp"):
        print(profile_tick.report(results["profile"][mode]), flush=True)
    results["pairs"] = bench_pairs.run()
    print(bench_pairs.report(results["pairs"]), flush=True)
    results["simulator"] = bench_sim.run()
    print(bench_sim.report(results["simulator"]), flush=True)
    (HERE / "results.json").write_text(json.dumps(results, indent=2))
    plot(results, ROOT / "docs" / "img" / "benchmarks.png")
    (ROOT / "docs" / "benchmarks.md").write_text(markdown(results))
    print("wrote benchmarks/results.json, docs/benchmarks.md, docs/img/benchmarks.png")


def plot(res: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    path.parent.mkdir(parents=True, exist_ok=True)
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4))
    names, med, p99, p999 = [], [], [], []
    for label, r in (("wbc sum", res["tick"]["sum"]), ("wbc sum\nunfused", res["tick"]["sum_unfused"]),
                     ("wbc qp", res["tick"]["qp"]), ("placo", res.get("placo", {}))):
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
    a.set_title("tick along the experiments (Justin)")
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
    t, placo = res["tick"], res.get("placo", {})
    v = res["versions"]
    lines = ["# Benchmarks", "",
             f"Measured by `make bench` on {res['date']}: {res['cpu']}, {res['cores']} cores; Python {v['python']}, "
             + ", ".join(f"{k} {val}" for k, val in v.items() if k != "python") + ".",
             "All figures come from one process run, the peers measured one after the other on the same states. "
             "These machines are shared and noisy: compare ratios within one run, not across runs.", "",
             "![benchmarks](img/benchmarks.png)", "",
             "## Control tick along the experiment trajectories", "",
             "`ctrl.compute(q, v, t)` on Justin with gravity, two TCP impedances, posture and skeleton avoidance "
             "(and in qp mode torque and joint limits), replayed on every tick of experiments 1 and 2 "
             "(real configurations with active pairs).", "",
             "| controller | median (us) | p99 (us) | p99.9 (us) | ticks | ours / placo |",
             "|---|---|---|---|---|---|"]
    labels = {"sum": "wbc, sum mode", "qp": "wbc, qp mode",
              "sum_unfused": "wbc, sum mode, unfused (each task's compute)"}
    for mode in ("sum", "qp", "sum_unfused"):
        r = t[mode]
        ratio = f"{r['ratio_to_placo']:.2f}" if "ratio_to_placo" in r else "n/a"
        lines.append(f"| {labels[mode]} | {r['median_us']:.1f} | {r['p99_us']:.1f} | {r['p999_us']:.1f} | {r['n']} "
                     f"| {ratio} |")
    if "median_us" in placo:
        lines.append(f"| placo DynamicsSolver | {placo['median_us']:.1f} | {placo['p99_us']:.1f} | "
                     f"{placo['p999_us']:.1f} | {placo['n']} | 1 |")
        lines += ["", "placo's problem (`benchmarks/bench_placo.py` gives every setting): the same URDF, the same 8 "
                  "capsules as coal capsules with the same 19 pairs in its collision model (distances checked "
                  "equal to ours), two frame tasks on the TCPs, a joint posture task, torque limits, gravity-only "
                  "dynamics, the passive torso joint coupled by a gear task, and its hard self-collision "
                  "constraint with trigger 0.30 m (our d_start). One placo tick is writing the state, "
                  "`update_kinematics()` and `solve(True)`. Its QP failed on "
                  f"{placo.get('failures', '?')} of {placo.get('states', '?')} replayed states (they are timed).",
                  "", "**Targets**: sum-mode tick at most 50 us: "
                  f"{t['sum']['median_us']:.1f} us, {met(t['sum']['median_us'] <= 50)}; at most 0.5x placo's: "
                  f"{t['sum'].get('ratio_to_placo', float('nan')):.2f}x, "
                  f"{met(t['sum'].get('ratio_to_placo', 9) <= 0.5)}; qp-mode tick at most 1.0x placo's: "
                  f"{t['qp'].get('ratio_to_placo', float('nan')):.2f}x, "
                  f"{met(t['qp'].get('ratio_to_placo', 9) <= 1.0)}; "
                  f"p99.9 under 1 ms: {t['sum']['p999_us']:.0f} us and {t['qp']['p999_us']:.0f} us, "
                  f"{met(max(t['sum']['p999_us'], t['qp']['p999_us']) < 1000)}.",
                  "", "The unfused row is the same controller with `Controller(..., fused=False)`: every task "
                  "through its own `compute`, one compiled call each; the fused tick runs the State and the "
                  "library's tasks in one compiled call (`wbc.tasks.fused`)."]
    else:
        lines += ["", placo.get("error", "")]
    for mode in ("sum", "qp"):
        prof = res["profile"][mode]
        lines += ["", f"### Where the {mode}-mode tick goes", "", "| call | median (us) | share |", "|---|---|---|"]
        for k, x in prof.items():
            if k not in ("mode", "fused"):
                lines.append(f"| {k} | {x:.1f} | {100 * x / prof['total']:.0f} % |")
    lines += ["", "## Pair evaluation alone", "",
              "Every pair's witness points, distance, normal and both 3 x nv Jacobians; random configurations.", "",
              "| skeleton | segments | pairs | analytic (us) | ns/pair | coal (us) | ns/pair | coal / analytic |",
              "|---|---|---|---|---|---|---|---|"]
    for r in res["pairs"]:
        a, c = r["analytic"], r["coal"]
        lines.append(f"| {r['robot']} | {r['segments']} | {r['pairs']} | {a['median_us']:.1f} | {a['ns_per_pair']:.0f} "
                     f"| {c['median_us']:.1f} | {c['ns_per_pair']:.0f} | {r['ratio_coal_over_analytic']:.1f} |")
    lines += ["", "## Simulator real-time factor at 1 kHz", "",
              "| mode | experiment 1 | experiment 2 |", "|---|---|---|"]
    for mode, exps in res["simulator"].items():
        lines.append(f"| {mode} | {exps['experiment1']['rtf']:.2f} | {exps['experiment2']['rtf']:.2f} |")
    lines += ["", "Raw numbers: `benchmarks/results.json`.", ""]
    return "\n".join(lines)


if __name__ == "__main__":
    main()
