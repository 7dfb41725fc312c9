"""Robot models and their specs. ``wbc.robots.load("justin")`` returns a :class:`wbc.Robot`.

A robot lives in a folder ``robots/<name>/`` with its URDF and a ``robot.toml`` that gives the URDF
file, the joint coupling, the arms, the neutral posture, the skeleton (segments and exclusions) and
the static environment; :func:`load_spec` reads it.
"""

from __future__ import annotations

from pathlib import Path

from wbc.collision.environment import add_world
from wbc.model.robot import Robot
from wbc.model.spec import read_spec

HERE = Path(__file__).resolve().parent

__all__ = ["HERE", "available", "load", "load_spec"]


def available() -> list[str]:
    """Names of the robots shipped in this folder."""
    return sorted(p.parent.name for p in HERE.glob("*/robot.toml"))


def load_spec(path: str | Path) -> Robot:
    """The robot of the robot.toml at path (:mod:`wbc.model.spec`), with its [[world]] entries'
    static capsules added (:func:`wbc.collision.environment.add_world`). Raises SkeletonError
    naming the file and the entry."""
    robot, world = read_spec(path)
    add_world(robot, world, Path(path))
    return robot


def load(name: str) -> Robot:
    """Load a shipped robot by name (see :func:`available`)."""
    names = available()
    if name not in names:
        raise ValueError(f"unknown robot {name!r}; available robots are {names}")
    return load_spec(HERE / name / "robot.toml")
