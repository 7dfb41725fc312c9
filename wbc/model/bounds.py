"""The physically plausible ranges of a robot's and its surroundings' parameters (docs/robustness.md,
"Plausibility"): constructors and specs refuse a value outside them with the accepted range, so
that ``d_start = 1e300`` (full effort at rest) or a capsule of radius 1e308 (avoidance off) is an
error at load time, not a behaviour at run time.
"""

from __future__ import annotations

import numpy as np

from wbc.checks import numbers

MAX_D_START = 2.0  #: m: the largest clearance at which a pair may start to repel
MAX_RADIUS = 2.0  #: m: the largest capsule radius (a segment's, an external's)
MAX_EFFORT = 1e5  #: N m or N: the largest drive effort limit a spec or URDF may give
MAX_SPEED = 1e3  #: rad/s or m/s: the largest speed limit a spec or URDF may give


def bounded(name: str, value, upper: float, unit: str) -> float:
    """value as a float in (0, upper] (a single number, not a bool), or a ValueError
    "<name> must be finite and > 0, at most <upper> (<unit>), got ..."."""
    arr = numbers(name, value, f"a number > 0, at most {upper:g} ({unit})")
    if arr.ndim != 0 or not 0.0 < float(arr) <= upper:  # NaN fails too
        raise ValueError(f"{name} must be finite and > 0, at most {upper:g} ({unit}), got {value!r}")
    return float(arr)


def in_range(value, upper: float) -> bool:
    """Whether value is a number (not a bool) in (0, upper]: the test :func:`bounded` makes, for
    callers that word their own error (a spec's entry)."""
    return isinstance(value, int | float | np.integer | np.floating) and not isinstance(value, bool | np.bool_) \
        and 0.0 < float(value) <= upper
