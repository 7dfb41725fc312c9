"""Writes human_reach.csv: a person in front of Justin reaches with the right hand past Justin's
left hand, towards the middle of its workspace, and back.

Run ``python wbc/sim/data/make_human_reach.py``; the output is deterministic. The person
(:class:`wbc.sim.human.HumanBody`'s lengths, constant throughout) stands on the floor (z = 0)
facing the robot, the pelvis ``DISTANCE`` in front of the robot's base along the horizontal
direction its tool axes point at ``robot.neutral()``. Timeline: still until ``T_REACH``; the
right hand moves on a straight line with a minimum-jerk profile (peak speed ``PEAK_SPEED``) to the
target, ``INSIDE`` from Justin's left TCP towards its right one, ``TOWARDS`` back towards the
person and ``ABOVE`` higher; it holds for ``HOLD``, retracts the same way and the person stands
still until ``DURATION``. The elbows come from a two-link inverse kinematics (upper arm; forearm
and hand in line) with the elbow swung back, out and down; the whole body sways rigidly about the
ankles by a few millimetres (sum of slow sines). Samples at ``RATE``, 6 decimals.
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pinocchio as pin
import wbc.robots

from wbc.collision.pairs import PairEvaluator
from wbc.sim.human import MARKERS, HumanBody, standing_markers

DISTANCE = 1.15  # pelvis in front of the robot's base (m)
ANKLE_HEIGHT = 0.08  # ankle joints above the floor (m)
T_REACH = 1.0  # start of the reach (s)
PEAK_SPEED = 1.2  # of the hand (m/s)
HOLD = 0.6  # at the target (s)
DURATION = 6.0  # (s)
RATE = 100.0  # samples per second (Hz)
INSIDE = 0.08  # target: from the left TCP towards the right one (m)
TOWARDS = 0.04  # ... back towards the person (m)
ABOVE = 0.03  # ... and up (m)
SWAY = ((0.0022, 0.23, 0.4), (0.0011, 0.41, 1.9))  # (amplitude rad, frequency Hz, phase rad) of each sine
POLE = (0.6, 0.3, -1.0)  # the elbow's preferred direction in (back, out, up) of the person

BODY = HumanBody()  # the person's lengths (m)

HERE = Path(__file__).resolve().parent


def min_jerk(tau: np.ndarray) -> np.ndarray:
    """10 tau^3 - 15 tau^4 + 6 tau^5 of tau clipped to [0, 1]: 0 to 1 with zero velocity and
    acceleration at both ends, peak slope 1.875 at tau = 0.5."""
    tau = np.clip(tau, 0.0, 1.0)
    return tau**3 * (10.0 - 15.0 * tau + 6.0 * tau**2)


def elbow(shoulder: np.ndarray, hand: np.ndarray, l1: float, l2: float, pole: np.ndarray) -> np.ndarray:
    """The elbow (3,) of a two-link arm of lengths l1 (shoulder-elbow) and l2 (elbow-hand) (m)
    reaching hand (3,) from shoulder (3,), in the plane that holds the pole direction (3,)."""
    r = hand - shoulder
    d = float(np.linalg.norm(r))
    if not abs(l1 - l2) < d < l1 + l2:
        raise ValueError(f"hand out of reach: {d:.3f} m from the shoulder, the arm spans {abs(l1 - l2):.3f} to "
                         f"{l1 + l2:.3f} m")
    u = r / d
    a = (l1**2 - l2**2 + d**2) / (2.0 * d)
    w = pole - u * (u @ pole)
    return shoulder + a * u + np.sqrt(l1**2 - a**2) * w / np.linalg.norm(w)


def arm_segments(robot) -> tuple[np.ndarray, np.ndarray]:
    """The world end points (S, 3), (S, 3) of the robot's arm segments (every segment but the
    torso's) at robot.neutral()."""
    ev = PairEvaluator(robot)
    ev.evaluate(robot.neutral())
    arm = [i for i, s in enumerate(robot.skeleton.segments) if s.name.startswith(("left_", "right_"))]
    return ev.end_a[arm].copy(), ev.end_b[arm].copy()


def point_segment(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distances (S,) from the point p (3,) to the segments [a, b] (S, 3)."""
    ab = b - a
    s = np.clip(np.einsum("ij,ij->i", p - a, ab) / np.einsum("ij,ij->i", ab, ab), 0.0, 1.0)
    return np.linalg.norm(a + s[:, None] * ab - p, axis=1)


def make(body: HumanBody = BODY) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """(t (N,), {marker: (N, 3)}) of the recording (world, m)."""
    robot = wbc.robots.load("justin")
    model, data = robot.model, robot.model.createData()
    pin.framesForwardKinematics(model, data, robot.full(robot.neutral()))
    tcp = {arm: data.oMf[model.getFrameId(robot.arms[arm].tcp)] for arm in ("left", "right")}
    axis = sum(tcp[arm].rotation[:, 2] for arm in tcp)  # the tool axes, z of the TCP frames
    ahead = np.array([axis[0], axis[1], 0.0]) / np.hypot(axis[0], axis[1])
    base = data.oMi[1].translation * np.array([1.0, 1.0, 0.0])  # the base on the floor
    floor = base + DISTANCE * ahead
    rest = standing_markers(body, floor=floor, forward=-ahead, ankle_height=ANKLE_HEIGHT)
    left, right = tcp["left"].translation, tcp["right"].translation
    # the person's right hand is on the robot's left
    up = np.array([0.0, 0.0, 1.0])
    target = left + INSIDE * (right - left) / np.linalg.norm(right - left) + TOWARDS * ahead + ABOVE * up

    t = np.round(np.arange(0.0, DURATION + 0.5 / RATE, 1.0 / RATE), 9)
    start = rest["right_hand"]
    reach_time = 1.875 * np.linalg.norm(target - start) / PEAK_SPEED
    s = min_jerk((t - T_REACH) / reach_time) - min_jerk((t - T_REACH - reach_time - HOLD) / reach_time)
    if T_REACH + 2 * reach_time + HOLD > DURATION:
        raise ValueError("the reach does not fit in DURATION")
    pivot = floor + np.array([0.0, 0.0, ANKLE_HEIGHT])
    out = {m: np.zeros((t.size, 3)) for m in MARKERS}
    side = np.cross(up, -ahead)  # the person's left
    for k, tk in enumerate(t):
        # sway: forward-back about the person's left axis, side to side about its forward axis
        angles = [a * np.sin(2 * np.pi * f * tk + ph) for a, f, ph in SWAY]
        R = pin.exp3(angles[0] * side + angles[1] * ahead)
        pose = {m: pivot + R @ (p - pivot) for m, p in rest.items()}
        pose["right_hand"] = (1.0 - s[k]) * pose["right_hand"] + s[k] * target
        for arm, out_sign in (("left", -1.0), ("right", 1.0)):
            pole = R @ (POLE[0] * ahead + POLE[1] * out_sign * -side + POLE[2] * up)
            shoulder, hand = pose[f"{arm}_shoulder"], pose[f"{arm}_hand"]
            e = elbow(shoulder, hand, body.upper_arm, body.forearm + body.hand, pole)
            pose[f"{arm}_elbow"] = e
            pose[f"{arm}_wrist"] = e + body.forearm * (hand - e) / np.linalg.norm(hand - e)
        for m in MARKERS:
            out[m][k] = pose[m]
    a, b = arm_segments(robot)
    gap = min(point_segment(p, a, b).min() for p in out["right_hand"])
    speed = np.linalg.norm(np.diff(out["right_hand"], axis=0), axis=1) * RATE
    print(f"person: floor point {floor.round(3).tolist()} m, facing {(-ahead).round(3).tolist()}; target "
          f"{target.round(3).tolist()} m, reach {reach_time:.3f} s from t = {T_REACH} s; closest hand marker to "
          f"Justin's arm segments {gap:.3f} m; peak hand speed {speed.max():.3f} m/s")
    return t, out


def write(path: Path, t: np.ndarray, markers: dict[str, np.ndarray]) -> None:
    """The CSV: t, then <marker>_x, _y, _z for every marker of MARKERS, 6 decimals."""
    with path.open("w", newline="") as fh:
        w = csv.writer(fh, lineterminator="\n")
        w.writerow(["t"] + [f"{m}_{c}" for m in MARKERS for c in "xyz"])
        for k, tk in enumerate(t):
            w.writerow([f"{tk:.6f}"] + [f"{x:.6f}" for m in MARKERS for x in markers[m][k]])


if __name__ == "__main__":
    write(HERE / "human_reach.csv", *make())
