"""Robot models and their specs. ``wbc.robots.load("justin")`` returns a :class:`wbc.Robot`.

A robot lives in a folder ``robots/<name>/`` with its URDF and a ``robot.toml`` that gives the URDF
file, the joint coupling, the arms, the neutral posture and the skeleton (segments and exclusions);
:func:`wbc.model.spec.load_spec` reads it.
"""

from __future__ import annotations

from pathlib import Path

from wbc.model.robot import Robot
from wbc.model.spec import load_spec

HERE = Path(__file__).resolve().parent

__all__ = ["HERE", "available", "load", "load_spec"]


def available() -> list[str]:
    """Names of the robots shipped in this folder."""
    return sorted(p.parent.name for p in HERE.glob("*/robot.toml"))


def load(name: str) -> Robot:
    """Load a shipped robot by name (see :func:`available`)."""
    names = available()
    if name not in names:
        raise ValueError(f"unknown robot {name!r}; available robots are {names}")
    return load_spec(HERE / name / "robot.toml")
