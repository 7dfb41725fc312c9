"""The robustness matrix of issue 21: the hands pushed together (wbc.scenarios.hands_together) and
the robot at rest, per robot, mode (sum, qp), plant (own, mujoco) and fault case, with the
controller's tick times measured in the same runs.

Cases (``CASES``; the controller is wbc.scenarios.hands_stack, arm_stack with TCPs that yield to
the pushes, told the delay where a case says so):

- ``none``: the push, no faults;
- ``untold3``: the push, Faults(delay=3e-3), the controller told nothing;
- ``told2_bias``: the push, Faults(delay=2e-3, tau_ext_bias=2.0, tau_ext_noise=1.0, seed=1), the
  controller told 2 ms;
- ``rest_noise``: no push, 2 s, Faults(tau_ext_noise=1.0, seed=1), no delay;
- ``rest_noise_told2``: no push, 2 s, Faults(delay=2e-3, tau_ext_noise=1.0, seed=1), told 2 ms.

Extra robots (``--extra``, e.g. a generated robot.toml) get ``EXTRA_CASES``: ``hold5`` (arm_stack,
no push, no faults, 5 s: the neutral held) and ``arm_push`` (wbc.scenarios.arm_push, 7 s).

Per run: the smallest clearance (contact: <= 0), the peak |v_i| / vmax_i over the run and outside
the transients (the first TRANSIENT s after each push starts and after it stops), the joint of the
latter, the fallback and saturated ticks, the largest joint drift from neutral, any exception (ERR
and its first line), and the time of every ``Controller.compute`` (median, p99.9, max), which the
harness measures around each call: wall time (time.perf_counter) and the thread's CPU time
(time.thread_time; a loaded machine preempts the process for ~4 ms now and then, which only the
wall time shows); a few untimed ticks per robot and mode first take numba's compilation out of the
first run's figures. ``ok`` applies the issue's done-when limits (each case's ``limit``: contact free
and the peak outside the transients within the limit; arm_push: contact free) and, separately,
``tick_ok``: no tick over 1 ms of wall time.

Run (MuJoCo may write MUJOCO_LOG.TXT into the working directory):
    .venv/bin/python benchmarks/robustness_matrix.py [--robots justin talos g1] [--modes sum qp]
        [--engines own mujoco] [--cases ...] [--extra robot.toml ...] [--json FILE]
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import subprocess
import sys
import time
import traceback
from dataclasses import dataclass
from pathlib import Path

import numpy as np

import wbc
from wbc.control.controller import Controller
from wbc.sim.campaign import robot_label
from wbc.sim.faults import Faults
from wbc.sim.scenarios import arm_stack, hands_forces, hands_stack, hands_together, resistible_force

ROBOTS = ("justin", "talos", "g1")
MODES = ("sum", "qp")
ENGINES = ("own", "mujoco")
TRANSIENT = 0.1  #: s after a push starts and after it stops left out of the "outside" peak
TICK_BUDGET = 1e-3  #: s: the control period; no tick may take longer


@dataclass(frozen=True)
class Case:
    """One fault case: the faults, the delay the controller is told (s), whether the hands are
    pushed, the default duration (s) and the done-when limit on |v| / vmax outside the transients
    (None: contact free only)."""

    faults: Faults | None
    told: float
    push: bool
    duration: float
    limit: float | None


CASES = {
    "none": Case(None, 0.0, True, 3.0, 1.5),
    "untold3": Case(Faults(delay=3e-3), 0.0, True, 3.0, 1.5),
    "told2_bias": Case(Faults(delay=2e-3, tau_ext_bias=2.0, tau_ext_noise=1.0, seed=1), 2e-3, True, 3.0, 1.5),
    "rest_noise": Case(Faults(tau_ext_noise=1.0, seed=1), 0.0, False, 2.0, 1.0),
    "rest_noise_told2": Case(Faults(delay=2e-3, tau_ext_noise=1.0, seed=1), 2e-3, False, 2.0, 1.0),
}
EXTRA_CASES = {
    "hold5": Case(None, 0.0, False, 5.0, 1.0),
    "arm_push": Case(None, 0.0, True, 7.0, None),
}
ALL_CASES = CASES | EXTRA_CASES


def load_robot(name: str) -> tuple[str, wbc.Robot]:
    """(label, robot): a shipped robot by name, else a robot.toml path (wbc.robots.load_spec),
    labelled by the file's stem (its folder's name for a robot.toml)."""
    if name in wbc.robots.available():
        return name, wbc.robots.load(name)
    path = Path(name)
    if not path.is_file():
        raise SystemExit(f"--robots/--extra: {name!r} is neither a shipped robot {wbc.robots.available()} "
                         "nor a robot.toml file")
    return robot_label(str(path.resolve())), wbc.robots.load_spec(path)


class TickTimes:
    """The wall and thread CPU times (s) of timed ticks, written into preallocated float arrays:
    a tuple kept per tick would itself feed Python's cyclic garbage collector, whose
    collections (1-2.5 ms once some thousands of such objects have piled up) then land inside
    the ticks being timed. Grows by doubling, outside the timed call."""

    def __init__(self, capacity: int = 1 << 14):
        if capacity < 1:
            raise ValueError(f"capacity must be >= 1 ticks, got {capacity!r}")
        self._buf = np.empty((capacity, 2))
        self.count = 0

    def add(self, wall: float, cpu: float) -> None:
        if self.count == len(self._buf):
            self._buf = np.concatenate([self._buf, np.empty_like(self._buf)])
        self._buf[self.count, 0] = wall
        self._buf[self.count, 1] = cpu
        self.count += 1

    def array(self) -> np.ndarray:
        """(n, 2): wall, CPU time (s) per tick."""
        return self._buf[: self.count].copy()


@contextlib.contextmanager
def timed_compute():
    """Collects the wall time and the thread's CPU time (s) of every Controller.compute call inside
    the block into the :class:`TickTimes` it yields (the class's method wrapped with
    time.perf_counter and time.thread_time, restored afterwards). On a loaded machine the wall time
    includes the ticks where the scheduler ran another process (about 4 ms each); the CPU time does
    not."""
    times = TickTimes()
    original = Controller.compute
    clock, cpu = time.perf_counter, time.thread_time

    def compute(self, *args, **kwargs):
        t0, c0 = clock(), cpu()
        out = original(self, *args, **kwargs)
        times.add(clock() - t0, cpu() - c0)
        return out

    Controller.compute = compute
    try:
        yield times
    finally:
        Controller.compute = original


def push_windows(case: str, duration: float) -> list[tuple[float, float]]:
    """(start, stop) s of each push of a case: hands_together's 0.5 s to duration - 0.5 s;
    arm_push's through the other arm (0.5 s to 0.55 duration - 0.2 s) and into the torso (0.55
    duration to duration - 0.5 s); none at rest."""
    if case == "arm_push":
        half = 0.55 * duration
        return [(0.5, half - 0.2), (half, duration - 0.5)]
    return [(0.5, duration - 0.5)] if ALL_CASES[case].push else []


def simulate(robot: wbc.Robot, mode: str, engine: str, case: str, duration: float, force: float | None):
    """The log of one run of a case."""
    c = ALL_CASES[case]
    if case == "arm_push":
        return wbc.scenarios.arm_push(robot, mode, duration=duration, progress=False, engine=engine)
    if c.push:
        return hands_together(robot, mode, duration=duration, force=force, faults=c.faults, engine=engine,
                              progress=False, controller=lambda r, m: hands_stack(r, m, force, delay=c.told))
    ctrl = arm_stack(robot, mode, delay=c.told)
    return wbc.Simulator(robot, ctrl, faults=c.faults, engine=engine).run(duration, progress=False, record=("q", "v"))


def run_case(robot: wbc.Robot, mode: str, engine: str, case: str, duration: float | None = None,
             force: float | None = None, label: str | None = None) -> dict:
    """One row of the matrix (see the module docstring); an exception becomes error = its first line."""
    c = ALL_CASES[case]
    duration = c.duration if duration is None else float(duration)
    row = {"robot": label or robot.name, "mode": mode, "engine": engine, "case": case, "duration": duration,
           "force": None, "error": None}
    if case == "arm_push":
        row["force"] = resistible_force(robot, "right" if "right" in robot.arms else next(iter(robot.arms)),
                                        robot.neutral())
    elif c.push:
        row["force"] = min(hands_forces(robot, force).values())
    with timed_compute() as times:
        try:
            log = simulate(robot, mode, engine, case, duration, force)
        except Exception as err:  # noqa: BLE001 - a failed run is a row of the table
            first = (str(err).strip().splitlines() or [type(err).__name__])[0]
            row["error"] = f"{type(err).__name__}: {first}"
            row["traceback"] = traceback.format_exc(limit=3)
            log = None
    ticks = times.array()
    if len(ticks):
        wall, cpu = ticks.T * 1e6
        row.update(tick_median_us=float(np.median(wall)), tick_p999_us=float(np.percentile(wall, 99.9)),
                   tick_max_us=float(wall.max()), ticks=len(wall),
                   ticks_over_budget=int((wall > 1e6 * TICK_BUDGET).sum()),
                   cpu_median_us=float(np.median(cpu)), cpu_p999_us=float(np.percentile(cpu, 99.9)),
                   cpu_max_us=float(cpu.max()), cpu_over_budget=int((cpu > 1e6 * TICK_BUDGET).sum()))
    if log is None:
        row.update(ok=False, tick_ok=False, cpu_ok=False)
        return row
    ratio = np.abs(log.v) / robot.speed_limit  # (N, nv), every tick (every = 1)
    outside = np.ones(len(log.t), dtype=bool)
    for start, stop in push_windows(case, duration):
        for t0 in (start, stop):
            outside &= ~((log.t >= t0) & (log.t < t0 + TRANSIENT))
    peak_out = ratio[outside].max(axis=0) if outside.any() else np.zeros(robot.nv)
    q0 = robot.neutral()
    drift = np.abs(np.array([robot.difference(q0, q) for q in log.q[:: max(1, len(log.t) // 500)]])).max()
    j_all, j_out = int(np.argmax(log.peaks.speed)), int(np.argmax(peak_out))
    row.update(min_clearance=log.min_clearance, contact=bool(log.min_clearance <= 0.0),
               peak_speed=float(log.peaks.speed[j_all]), peak_joint=robot.v_names[j_all],
               outside_speed=float(peak_out[j_out]), outside_joint=robot.v_names[j_out],
               fallbacks=int(log.peaks.fallbacks), saturated=int(log.peaks.saturated), drift_rad=float(drift))
    row["ok"] = not row["contact"] and (c.limit is None or row["outside_speed"] <= c.limit)
    row["tick_ok"] = row["ticks_over_budget"] == 0
    row["cpu_ok"] = row["cpu_over_budget"] == 0
    return row


def run(robots=ROBOTS, modes=MODES, engines=ENGINES, cases=tuple(CASES), extra=(), extra_cases=tuple(EXTRA_CASES),
        duration: float | None = None, echo=None) -> dict:
    """The matrix: every robot x mode x engine x case, then the extra robots with extra_cases.
    duration overrides the cases' own (s); echo(row) is called after each run."""
    meta = {"loadavg_start": os.getloadavg(), "commit": commit(), "started": time.strftime("%Y-%m-%dT%H:%M:%S"),
            "cpus": os.cpu_count()}
    rows = []
    for names, chosen in ((robots, cases), (extra, extra_cases)):
        for name in names:
            label, robot = load_robot(name)
            for mode in modes:
                warm_up(robot, mode)
                for engine in engines:
                    for case in chosen:
                        row = run_case(robot, mode, engine, case, duration=duration, label=label)
                        rows.append(row)
                        if echo is not None:
                            echo(row)
    meta["loadavg_end"] = os.getloadavg()
    return {"meta": meta, "rows": rows}


def warm_up(robot: wbc.Robot, mode: str) -> None:
    """A few ticks of the mode's stack, untimed: the first tick of a process compiles what numba has
    not cached (0.3 s on Justin in a fresh checkout), which is no tick of the loop."""
    ctrl = arm_stack(robot, mode, delay=2e-3)
    q, v = robot.neutral(), np.zeros(robot.nv)
    for k in range(3):
        ctrl.compute(q, v, k * 1e-3, np.zeros(robot.nv))


def commit() -> str:
    """The checkout's commit (short), "+dirty" when wbc/, tasks/ or robots/ have uncommitted changes."""
    root = Path(wbc.__file__).resolve().parent.parent
    try:
        head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=root, capture_output=True, text=True,
                              check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--", "wbc", "tasks", "robots"], cwd=root,
                               capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
    return head + ("+dirty" if dirty else "")


def _f(x, fmt: str) -> str:
    return "-" if x is None else format(x, fmt)


def _ticks(r: dict) -> str:
    if "tick_median_us" not in r:
        return "- | - | -"
    return (f"{r['tick_median_us']:.0f} / {r['tick_p999_us']:.0f} / {r['tick_max_us']:.0f} | "
            f"{r['cpu_p999_us']:.0f} / {r['cpu_max_us']:.0f} | {r['ticks_over_budget']} / {r['cpu_over_budget']}")


def table(res: dict) -> str:
    """The matrix as a markdown table, with the machine's load and the commit."""
    meta = res["meta"]
    lines = [f"commit {meta['commit']}, {meta['started']}, {meta['cpus']} CPUs, load average (1, 5, 15 min) at the "
             f"start {', '.join(f'{x:.2f}' for x in meta['loadavg_start'])}, at the end "
             f"{', '.join(f'{x:.2f}' for x in meta['loadavg_end'])}", "",
             "| robot | F (N) | mode | plant | case | min clear (m) | peak ×vmax | outside ×vmax (joint) | limit | "
             "fallb. | sat. | drift (rad) | tick wall med / p99.9 / max (µs) | CPU p99.9 / max (µs) | "
             "> 1 ms wall / CPU | ok |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in res["rows"]:
        limit = ALL_CASES[r["case"]].limit
        head = f"| {r['robot']} | {_f(r['force'], '.1f')} | {r['mode']} | {r['engine']} | {r['case']} |"
        if r["error"]:
            lines.append(f"{head} ERR: {r['error'][:120]} | | | {_f(limit, '.1f')} | | | | {_ticks(r)} | no |")
            continue
        clear = f"{r['min_clearance']:.3f}" + (" CONTACT" if r["contact"] else "")
        lines.append(f"{head} {clear} | {r['peak_speed']:.2f} | {r['outside_speed']:.2f} ({r['outside_joint']}) | "
                     f"{_f(limit, '.1f')} | {r['fallbacks']} | {r['saturated']} | {r['drift_rad']:.3f} | {_ticks(r)} | "
                     f"{'yes' if r['ok'] else 'NO'} |")
    return "\n".join(lines)


def compact(res: dict) -> str:
    """One row per robot and case, one column per mode and plant: the peak |v| / vmax outside the
    transients (ERR for a failed run, "C" after a run with contact), with the smallest clearance
    and the fallback ticks over those runs."""
    rows = res["rows"]
    combos = list(dict.fromkeys((r["mode"], r["engine"]) for r in rows))
    lines = ["| robot | case | F (N) | limit | " + " | ".join(f"{m} {e}" for m, e in combos)
             + " | min clear (m) | fallb. |", "|---|---|---|---|" + "---|" * len(combos) + "---|---|"]
    for robot, case in dict.fromkeys((r["robot"], r["case"]) for r in rows):
        mine = {(r["mode"], r["engine"]): r for r in rows if r["robot"] == robot and r["case"] == case}
        cells, clear, fallbacks = [], [], 0
        for combo in combos:
            r = mine.get(combo)
            if r is None:
                cells.append("")
            elif r["error"]:
                cells.append("ERR")
            else:
                cells.append(f"{r['outside_speed']:.2f}" + (" C" if r["contact"] else ""))
                clear.append(r["min_clearance"])
                fallbacks += r["fallbacks"]
        force = next((r["force"] for r in mine.values() if r["force"] is not None), None)
        lines.append(f"| {robot} | {case} | {_f(force, '.1f')} | {_f(ALL_CASES[case].limit, '.1f')} | "
                     + " | ".join(cells) + f" | {_f(min(clear) if clear else None, '.3f')} | {fallbacks} |")
    return "\n".join(lines)


def tick_summary(res: dict) -> str:
    """Per robot, over all its runs: the worst run's p99.9 and the max tick (µs), wall and CPU, and
    how many ticks took over 1 ms."""
    lines = ["| robot | runs | ticks | wall p99.9 (worst run) / max (µs) | CPU p99.9 (worst run) / max (µs) | "
             "> 1 ms wall / CPU |", "|---|---|---|---|---|---|"]
    for robot in dict.fromkeys(r["robot"] for r in res["rows"]):
        rows = [r for r in res["rows"] if r["robot"] == robot and "tick_max_us" in r]
        if rows:
            lines.append(f"| {robot} | {len(rows)} | {sum(r['ticks'] for r in rows)} | "
                         f"{max(r['tick_p999_us'] for r in rows):.0f} / {max(r['tick_max_us'] for r in rows):.0f} | "
                         f"{max(r['cpu_p999_us'] for r in rows):.0f} / {max(r['cpu_max_us'] for r in rows):.0f} | "
                         f"{sum(r['ticks_over_budget'] for r in rows)} / {sum(r['cpu_over_budget'] for r in rows)} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--robots", nargs="*", default=list(ROBOTS), help="shipped robot names or robot.toml paths")
    parser.add_argument("--modes", nargs="+", default=list(MODES), choices=MODES)
    parser.add_argument("--engines", nargs="+", default=list(ENGINES), choices=ENGINES)
    parser.add_argument("--cases", nargs="+", default=list(CASES), choices=list(CASES))
    parser.add_argument("--extra", nargs="*", default=[], help="robots (names or robot.toml paths) for the extra cases")
    parser.add_argument("--extra-cases", nargs="+", default=list(EXTRA_CASES), choices=list(EXTRA_CASES))
    parser.add_argument("--duration", type=float, default=None, help="override every case's duration (s)")
    parser.add_argument("--json", type=Path, default=None, help="write the rows and the machine's load here")
    args = parser.parse_args(argv)

    def echo(r):
        state = r["error"] or (f"clear {r['min_clearance']:.3f} out {r['outside_speed']:.2f}x "
                               f"({r['outside_joint']}) p99.9 {r.get('tick_p999_us', 0):.0f} us")
        print(f"  {r['robot']} {r['mode']} {r['engine']} {r['case']}: {state}", file=sys.stderr, flush=True)

    res = run(args.robots, args.modes, args.engines, args.cases, args.extra, args.extra_cases, args.duration, echo)
    print(table(res))
    print()
    print(compact(res))
    print()
    print(tick_summary(res))
    if args.json is not None:
        args.json.write_text(json.dumps(res, indent=1, default=float))
    return res


if __name__ == "__main__":
    main()
