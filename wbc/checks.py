"""Argument checks for the API boundary: each raises ValueError naming the argument."""

from __future__ import annotations

import numpy as np


def nonnegative(name: str, value, size: int | None = None) -> np.ndarray:
    """value as a float array, broadcast to (size,) if size is given; finite and >= 0."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number or an array of numbers, got {value!r}") from None
    if size is not None:
        if arr.ndim == 0:
            arr = np.full(size, float(arr))
        elif arr.shape != (size,):
            raise ValueError(f"{name} must be a number or have shape ({size},), got shape {arr.shape}")
    if not np.all(np.isfinite(arr)) or np.any(arr < 0):
        raise ValueError(f"{name} must be finite and >= 0, got {value!r}")
    return arr


def positive(name: str, value) -> float:
    """value as a finite float > 0."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number > 0, got {value!r}") from None
    if not (np.isfinite(x) and x > 0):
        raise ValueError(f"{name} must be finite and > 0, got {value!r}")
    return x


def choice(name: str, value, allowed) -> str:
    """value if it is one of allowed."""
    if value not in allowed:
        raise ValueError(f"{name} must be one of {tuple(allowed)}, got {value!r}")
    return value


def scalar(name: str, value) -> float:
    """value as a finite float >= 0 (a single number)."""
    arr = nonnegative(name, value)
    if arr.ndim != 0:
        raise ValueError(f"{name} must be a single number, got {value!r}")
    return float(arr)
