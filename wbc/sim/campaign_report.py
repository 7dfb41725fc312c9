"""The report of a push campaign (:mod:`wbc.sim.campaign`): a table per robot and mode with the
resistible pushes, those beyond the drives on the way and the overpowering ones apart (runs,
contacts, worst clearance and its seed, the force at first contact, peak speed and torque
ratios), the worst runs with their seeds and the code that replays each, and a histogram of the
runs' smallest clearances (:func:`campaign_report` writes ``report.html``, self-contained, and ``clearance.png``)."""

from __future__ import annotations

import base64
import html
import io
import math
import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

import wbc.robots
from wbc.checks import integer
from wbc.sim.campaign import GROUPS, Outcome, robot_label, summaries

#: the table's columns: (heading, summary key, format)
COLUMNS = (("runs", "runs", "{}"), ("contacts", "contacts", "{}"), ("worst clearance (m)", "worst_clearance", "{:.3f}"),
           ("worst seed", "worst_seed", "{}"), ("first contact force (N)", "first_contact_force", "{:.0f}"),
           ("peak speed / limit", "speed", "{:.2f}"), ("peak torque / limit", "torque", "{:.2f}"),
           ("fallback ticks", "fallback_ticks", "{}"))
GROUP_TEXT = {"resistible": "within the drives (ratio <= 1 at neutral and on the way)",
              "overpowering_on_the_way": "beyond the drives on the way (ratio <= 1 at neutral, > 1 later)",
              "overpowering": "beyond the drives (ratio > 1 at neutral)", "unrated": "not rated"}
COLOURS = {"resistible": "tab:blue", "overpowering_on_the_way": "tab:purple", "overpowering": "tab:red",
           "unrated": "tab:grey"}
RULE = ("A push is within what the robot's drives can resist when, at the neutral posture, the static torque "
        "it needs plus the gravity torque stays within every joint's effort limit: "
        "max_i (|J_f^T F|_i + |g_i|) / effort_i <= 1, with F the push's force along the direction from the "
        "pushed frame to its target and J_f the frame's linear Jacobian (wbc.sim.campaign.resist_ratio). "
        "The same ratio is measured along each run, at every tick's configuration with the push's force of "
        "that tick, up to the first contact (Outcome.path_ratio): a push within the drives at neutral whose "
        "ratio exceeds 1 on the way is reported apart, as beyond the drives on the way.")


def _check(outcomes: Sequence[Outcome]) -> list[Outcome]:
    outcomes = list(outcomes)
    if not outcomes or not all(isinstance(o, Outcome) for o in outcomes):
        raise ValueError("outcomes must be a non-empty sequence of wbc.sim.campaign.Outcome")
    return outcomes


def table(outcomes: Sequence[Outcome]) -> list[dict]:
    """One row per (robot, mode, group), sorted: {"robot", "mode", "group", and the
    :func:`wbc.sim.campaign.summary` of those runs}."""
    rows = [{"robot": r, "mode": m, "group": g, **s} for (r, m, g), s in summaries(_check(outcomes)).items()]
    order = {g: k for k, g in enumerate((*GROUPS, "unrated"))}
    return sorted(rows, key=lambda row: (row["robot"], row["mode"], order[row["group"]]))


def _cell(fmt: str, value) -> str:
    return "-" if value is None or isinstance(value, float) and math.isnan(value) else fmt.format(value)


def table_text(outcomes: Sequence[Outcome]) -> str:
    """The table as text (columns aligned), for a terminal."""
    heads = ["robot", "mode", "pushes", *(h for h, _, _ in COLUMNS)]
    body = [[robot_label(r["robot"]), r["mode"], r["group"], *(_cell(f, r[k]) for _, k, f in COLUMNS)]
            for r in table(outcomes)]
    widths = [max(len(x) for x in col) for col in zip(heads, *body, strict=True)]
    return "\n".join("  ".join(x.ljust(w) if k < 3 else x.rjust(w) for k, (x, w) in enumerate(zip(line, widths,
                                                                                                  strict=True)))
                     for line in [heads, *body])


def replay_code(outcome: Outcome) -> str:
    """Python that replays a run and writes its HTML replay (default controller and Simulator
    arguments; add the campaign's if it had others)."""
    p, spec = outcome.push, outcome.robot or "justin"
    load = f"wbc.robots.load({spec!r})" if spec in wbc.robots.available() else f"wbc.robots.load_spec({spec!r})"
    push = f"Push({p.kind!r}, {p.frame!r}, {tuple(p.target)!r}, {p.force!r}, {p.seed})"
    duration = 1.5 if math.isnan(outcome.duration) else outcome.duration
    return (f"import wbc.robots, wbc.viz; from wbc.sim.campaign import Push, push_log; robot = {load}; "
            f"log = push_log(robot, {push}, {outcome.mode!r}, {duration!r}); "
            f"wbc.viz.replay_html(log, robot, 'seed{p.seed}_{outcome.mode}.html')")


def worst_runs(outcomes: Sequence[Outcome], n: int = 10) -> list[Outcome]:
    """The n runs with the smallest clearance, smallest first."""
    return sorted(_check(outcomes), key=lambda o: o.min_clearance)[:integer("n", n, 1)]


def clearance_figure(outcomes: Sequence[Outcome]) -> Figure:
    """Histograms of the runs' smallest clearance (m), one panel per robot and mode, the groups
    (:data:`wbc.sim.campaign.GROUPS`) stacked in their colours; d_start and contact (0) marked."""
    outcomes = _check(outcomes)
    panels = sorted({(o.robot, o.mode) for o in outcomes})
    cols = min(2, len(panels))
    rows = math.ceil(len(panels) / cols)
    fig = Figure(figsize=(5.0 * cols, 3.0 * rows + 0.4), layout="constrained")
    axes = np.atleast_1d(fig.subplots(rows, cols, squeeze=False)).ravel()
    finite = [o.min_clearance for o in outcomes if math.isfinite(o.min_clearance)]
    starts = [o.d_start for o in outcomes if math.isfinite(o.d_start)]
    hi = max(finite + starts + [0.05])
    lo = min(finite + [0.0])
    bins = np.linspace(lo, hi, 31)
    for ax, (robot, mode) in zip(axes, panels, strict=False):
        mine = [o for o in outcomes if (o.robot, o.mode) == (robot, mode)]
        groups = [g for g in (*GROUPS, "unrated") if any(o.group == g for o in mine)]
        data = [[o.min_clearance for o in mine if o.group == g and math.isfinite(o.min_clearance)] for g in groups]
        ax.hist(data, bins=bins, stacked=True, color=[COLOURS[g] for g in groups], edgecolor="white", linewidth=0.5,
                label=[f"{g} ({len(d)})" for g, d in zip(groups, data, strict=True)])
        d_start = max((o.d_start for o in mine if math.isfinite(o.d_start)), default=math.nan)
        if math.isfinite(d_start):
            ax.axvline(d_start, color="k", ls="--", lw=1, label=f"d_start {d_start:.2f} m")
        ax.axvline(0.0, color="tab:orange", lw=1, label="contact")
        ax.set_title(f"{robot_label(robot)}, {mode} mode ({len(mine)} runs)")
        ax.set_xlabel("smallest clearance of the run (m)")
        ax.set_ylabel("runs")
        ax.legend(fontsize=8)
    for ax in axes[len(panels):]:
        ax.set_visible(False)
    return fig


def _table_html(rows: list[dict]) -> str:
    head = "".join(f"<th>{html.escape(h)}</th>" for h in ("robot", "mode", "pushes", *(c[0] for c in COLUMNS)))
    body = []
    for r in rows:
        cells = [robot_label(r["robot"]), r["mode"], GROUP_TEXT[r["group"]], *(_cell(f, r[k]) for _, k, f in COLUMNS)]
        body.append(f'<tr class="{r["group"]}">' + "".join(f"<td>{html.escape(c)}</td>" for c in cells) + "</tr>")
    return f"<table><thead><tr>{head}</tr></thead><tbody>{''.join(body)}</tbody></table>"


def _worst_html(worst: list[Outcome]) -> str:
    heads = ("robot", "mode", "seed", "kind", "frame", "force (N)", "resist ratio", "on the way", "pushes",
             "min clearance (m)", "contact", "replay")
    rows = []
    for o in worst:
        cells = [robot_label(o.robot), o.mode, str(o.push.seed), o.push.kind, o.push.frame, f"{o.push.force:.1f}",
                 _cell("{:.2f}", o.resist_ratio), _cell("{:.2f}", o.path_ratio), o.group, f"{o.min_clearance:.4f}",
                 "yes" if o.contact else "no"]
        rows.append("<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in cells)
                    + f"<td><code>{html.escape(replay_code(o))}</code></td></tr>")
    head = "".join(f"<th>{h}</th>" for h in heads)
    return f"<table class='worst'><thead><tr>{head}</tr></thead><tbody>{''.join(rows)}</tbody></table>"


STYLE = """body{font-family:sans-serif;margin:1.5em;max-width:80em}table{border-collapse:collapse;margin:1em 0}
td,th{border:1px solid #bbb;padding:.25em .5em;font-size:.9em}td{text-align:right}th{background:#eee}
tr.overpowering td{background:#fdecec}tr.overpowering_on_the_way td{background:#fff3e0}
code{font-size:.8em;white-space:pre-wrap;text-align:left;display:block}
img{max-width:100%}"""


def campaign_report(outcomes: Sequence[Outcome], out_dir: str | os.PathLike, worst: int = 10) -> dict[str, Path]:
    """Write ``report.html`` (self-contained: the robot x mode table with the groups
    apart, the ``worst`` runs with their seeds and replay code, the clearance
    histograms inline) and ``clearance.png`` into out_dir (made if missing); their paths
    {"html": ..., "png": ...}."""
    outcomes, worst = _check(outcomes), integer("worst", worst, 1)
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise ValueError(f"out_dir must be a folder (made if missing), got the file {str(out)!r}")
    out.mkdir(parents=True, exist_ok=True)
    fig = clearance_figure(outcomes)
    png = out / "clearance.png"
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=110)
    png.write_bytes(buffer.getvalue())
    image = base64.b64encode(buffer.getvalue()).decode()
    robots = sorted({robot_label(o.robot) for o in outcomes})
    page = f"""<!DOCTYPE html>
<html><head><meta charset="utf-8"><title>Push campaign: {html.escape(', '.join(robots))}</title>
<style>{STYLE}</style></head><body>
<h1>Push campaign: {html.escape(', '.join(robots))}</h1>
<p>{len(outcomes)} runs. {html.escape(RULE)} Pushes beyond the drives (shaded) overpower the robot whatever
the controller does; they are reported apart.</p>
<h2>Robot &times; mode</h2>
{_table_html(table(outcomes))}
<h2>Smallest clearance per run</h2>
<img alt="histograms of the smallest clearance per run" src="data:image/png;base64,{image}">
<h2>The {min(worst, len(outcomes))} worst runs</h2>
<p>Each row's code replays the run alone (with the default controller and Simulator arguments) and writes its
HTML replay.</p>
{_worst_html(worst_runs(outcomes, worst))}
</body></html>
"""
    path = out / "report.html"
    path.write_text(page)
    return {"html": path, "png": png}
