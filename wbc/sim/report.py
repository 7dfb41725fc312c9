"""Figures and tables from simulation logs: the paper's Fig. 6, the per-pair summary, the torso's
share of the avoidance (the paper's symmetry remark, sec. III), how near the joints came to
their limits, and a standing humanoid's balance (:func:`standing`)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from wbc.model.robot import Robot
from wbc.sim.humanoid import StandRecord
from wbc.sim.simulator import Log


def avoidance_torque(log: Log) -> np.ndarray:
    """(N, nv) the skeleton avoidance task's torque (the task named "skeleton")."""
    if "skeleton" not in log.task_torques:
        raise ValueError(f"the log has no task named 'skeleton'; tasks are {list(log.task_torques)}")
    return log.task_torques["skeleton"]


def torso_joints(robot: Robot) -> list[int]:
    """Indices in q of the torso joints (names starting with "torso")."""
    return [k for k, n in enumerate(robot.joint_names) if n.startswith("torso")]


def limit_use(log: Log, robot: Robot) -> dict:
    """How near the run came to the robot's limits, over every tick: the peak |v_i| / vmax_i
    ("speed", and its joint "speed_joint"), the peak commanded |tau_i| / effort_i before the drives
    clipped it ("torque"), and the deepest excursion past a position limit ("beyond", rad or m; 0
    if none, and its joint "beyond_joint")."""
    pk = log.peaks
    j, b = int(np.argmax(pk.speed)), int(np.argmax(pk.beyond))
    return {"speed": float(pk.speed[j]), "speed_joint": robot.v_names[j], "torque": float(pk.command.max()),
            "beyond": float(pk.beyond[b]), "beyond_joint": robot.v_names[b]}


def summary(log: Log, d_start: float) -> str:
    """A table: minimum clearance per pair that came within d_start, peak avoidance torque,
    whether any capsule touched."""
    tau = avoidance_torque(log)
    cmin = log.clearance.min(axis=0)
    shown = [k for k in np.argsort(cmin) if cmin[k] < d_start]
    names = {k: " - ".join(log.pair_names[k]) for k in shown}
    w = max([len(n) for n in names.values()] + [26]) + 2  # long URDF link names stay in columns
    rows = [f"{'pair':<{w}}{'min clearance (m)':>18}{'at t (s)':>10}"]
    for k in shown:
        rows.append(f"{names[k]:<{w}}{cmin[k]:>18.3f}{log.t[np.argmin(log.clearance[:, k])]:>10.2f}")
    j = np.unravel_index(np.argmax(np.abs(tau)), tau.shape)
    rows.append(f"peak avoidance torque {np.abs(tau).max():.1f} N m (joint {j[1]}, t = {log.t[j[0]]:.2f} s)")
    touched = log.min_clearance <= 0.0
    rows.append(f"capsules touched: {'YES' if touched else 'no'} (smallest clearance {log.min_clearance:.3f} m)")
    return "\n".join(rows)


def torso_share(log: Log, robot: Robot, window: tuple[float, float]) -> float:
    """RMS of the change of avoidance torque on the torso joints over the RMS on the arm joints,
    during the time window (s); the change is taken from the first tick, so that the constant
    repulsion present at rest (upper arms near the abdomen) does not count."""
    tau = avoidance_torque(log)
    sel = (log.t >= window[0]) & (log.t <= window[1])
    dtau = tau[sel] - tau[0]
    torso = torso_joints(robot)
    arms = [k for arm in robot.arms.values() for k in arm.joints]
    return float(np.sqrt(np.mean(dtau[:, torso] ** 2)) / np.sqrt(np.mean(dtau[:, arms] ** 2)))


def near_pairs(log: Log, robot: Robot, d_start: float) -> list[tuple[int, str]]:
    """The pairs whose clearance came below d_start (m) during the run, nearest first: (pair index
    in log.clearance, label "segment (joint) - segment (joint)", each segment with the model joint
    it hangs on, "world" for an external capsule)."""
    if log.clearance is None:
        raise ValueError("the log has no clearance: run the simulation with record including 'clearance'")
    sk = robot.skeleton
    cmin = log.clearance.min(axis=0)

    def named(segment: str) -> str:
        return f"{segment} ({robot.model.names[int(sk.joint[sk.index(segment)])]})"

    return [(int(k), f"{named(log.pair_names[k][0])} - {named(log.pair_names[k][1])}")
            for k in np.argsort(cmin, kind="stable") if cmin[k] < d_start]


def fig6a(log: Log, robot: Robot, d_start: float) -> Figure:
    """Fig. 6a for any robot: the clearance (m) over the run's time (s) of every pair that came
    within d_start (:func:`near_pairs`), with the d_start line."""
    pairs = near_pairs(log, robot, d_start)
    fig = Figure(figsize=(9, 4.5 + 0.11 * len(pairs)), layout="constrained")
    ax = fig.subplots(1, 1)
    for k, label in pairs:
        ax.plot(log.t, log.clearance[:, k], label=label)
    if not pairs:
        ax.text(0.5, 0.5, f"no pair came within d_start = {d_start:g} m", transform=ax.transAxes, ha="center")
    ax.axhline(d_start, color="k", ls="--", lw=1, label="d_start")
    ax.set_xlim(log.t[0], log.t[-1])
    ax.set_ylim(min(0.0, float(log.clearance.min())), 1.5 * d_start)
    ax.set_ylabel("clearance (m)")
    fig.legend(fontsize=6, ncol=2, loc="outside lower center")
    ax.grid(alpha=0.3)
    ax.set_title(f"(a) the pairs that came within d_start ({len(pairs)} of {len(log.pair_names)} pairs)")
    ax.set_xlabel("t (s)")
    return fig


def fig6b(log: Log, robot: Robot) -> Figure:
    """Fig. 6b: the avoidance torques (N m or N) per joint over the run's time (s), one panel for
    the joints of no arm (torso, base) when there are any, then one per arm."""
    tau = avoidance_torque(log)
    in_arm = {k for arm in robot.arms.values() for k in arm.joints}
    rest = [k for k in range(robot.nv) if k not in in_arm]
    groups = [("no arm", rest)] if rest else []
    groups += [(f"{name} arm", list(arm.joints)) for name, arm in robot.arms.items()]
    fig = Figure(figsize=(9, 2.3 * len(groups) + 0.5))
    axes = np.atleast_1d(fig.subplots(len(groups), 1, sharex=True))
    for ax, (label, idx) in zip(axes, groups, strict=True):
        for k in idx:
            ax.plot(log.t, tau[:, k], label=robot.v_names[k])
        ax.set_ylabel(f"{label} (N m)")
        ax.set_xlim(log.t[0], log.t[-1])
        ax.legend(fontsize=6, ncol=1, loc="upper left", bbox_to_anchor=(1.01, 1.0))
        ax.grid(alpha=0.3)
    _finish(fig, axes, "(b) avoidance torques per joint")
    return fig


def fig6(log: Log, robot: Robot, d_start: float, out: str | Path, stem: str) -> list[Path]:
    """The paper's Fig. 6 for any robot: (a) :func:`fig6a`, (b) :func:`fig6b`. Writes two PNGs
    ``<stem>_fig6a_distances.png`` and ``<stem>_fig6b_torques.png`` under ``out``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    paths = [out / f"{stem}_fig6a_distances.png", out / f"{stem}_fig6b_torques.png"]
    for fig, path in zip((fig6a(log, robot, d_start), fig6b(log, robot)), paths, strict=True):
        fig.savefig(path, dpi=110)
    return paths


def _finish(fig: Figure, axes, title: str) -> None:
    """Title the top panel, label the time axis (s) and lay the figure out (a Figure without pyplot:
    no GUI backend, nothing to close)."""
    axes[0].set_title(title)
    axes[-1].set_xlabel("t (s)")
    fig.tight_layout()


def standing(rec: StandRecord, title: str = "") -> Figure:
    """A standing run (:class:`wbc.sim.humanoid.StandRecord`) in five panels: the centre of mass's
    ground path against the support polygon (m); over time, the centre of mass's margin in the
    polygon of the loaded soles (m, > 0 inside); each sole's centre-of-pressure margin (m, the
    controller's forces); each foot's floor force against its friction cone (|f_t| / (mu f_n),
    MuJoCo's; <= 1 inside); and the smallest skeleton clearance (m)."""
    fig = Figure(figsize=(11, 7.5), layout="constrained")
    grid = fig.add_gridspec(4, 2, width_ratios=(1, 2))
    ground = fig.add_subplot(grid[:, 0])
    if rec.support is not None and len(rec.support):
        poly = np.vstack([rec.support, rec.support[:1]])
        ground.fill(poly[:, 0], poly[:, 1], alpha=0.15, color="C0", label="support polygon")
        ground.plot(poly[:, 0], poly[:, 1], color="C0")
    if rec.com is not None:
        ground.plot(rec.com[:, 0], rec.com[:, 1], color="C3", lw=1, label="centre of mass")
    ground.set_aspect("equal")
    ground.set_xlabel("x (m)")
    ground.set_ylabel("y (m)")
    ground.legend(loc="lower left", fontsize=8)
    t, k = rec.t, rec.settled
    panels = [("CoM margin (m)", [rec.com_margin]), ("CoP margin (m)", list(rec.cop_margin.T)),
              ("|f_t| / (mu f_n)", list(rec.cone.T))]
    axes = [fig.add_subplot(grid[i, 1]) for i in range(4)]
    for ax, (label, series) in zip(axes, panels, strict=False):
        for i, y in enumerate(series):
            ax.plot(t[k], y[k], lw=0.8, label=rec.feet[i] if len(series) > 1 else None)
        ax.axhline(1.0 if label.startswith("|f_t|") else 0.0, color="k", lw=0.6, ls="--")
        ax.set_ylabel(label)
        if len(series) > 1:
            ax.legend(fontsize=8, loc="upper right")
    clearance = rec.log.clearance
    if clearance is not None and clearance.size:
        axes[3].plot(rec.log.t, clearance.min(axis=1), lw=0.8, color="C2")
    axes[3].axhline(0.0, color="k", lw=0.6, ls="--")
    axes[3].set_ylabel("min clearance (m)")
    axes[3].set_xlabel("t (s)")
    if title:
        fig.suptitle(title)
    return fig
