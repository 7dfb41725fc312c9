"""`make demo`: loads Justin and prints its skeleton's pair table at the neutral posture."""

from __future__ import annotations

import wbc.robots
from wbc.pairs import PairEvaluator


def main() -> None:
    robot = wbc.robots.load("justin")
    print(robot)
    res = PairEvaluator(robot).evaluate(robot.neutral())
    print(f"Skeleton pairs of {robot.name} at the neutral posture (m):")
    print(robot.skeleton.table(res.d, res.clearance))
    print(f"minimum clearance {res.clearance.min():.3f} m ({' - '.join(res.names[res.clearance.argmin()])})")


if __name__ == "__main__":
    main()
