"""Argument checks for the API boundary: each raises ValueError naming the argument.

Numbers are ints and floats (Python's or numpy's) and arrays of them; a bool is not a number here
(``radius = true`` must not become a 1 m capsule), nor is a string that spells one.
"""

from __future__ import annotations

import os
from pathlib import Path

import numba
import numpy as np
import pinocchio as pin


def numbers(name: str, value, what: str) -> np.ndarray:
    """value as a float array of any shape, or a ValueError "<name> must be <what>, got ..." for
    bools, strings and non-numbers (the caller checks the shape and the range)."""
    if isinstance(value, bool | np.bool_ | str | bytes):
        raise ValueError(f"{name} must be {what}, got {value!r}")
    try:
        raw = np.asarray(value)
        if raw.dtype.kind in "bUSVcMm":
            raise ValueError
        return np.asarray(raw, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be {what}, got {value!r}") from None


def nonnegative(name: str, value, size: int | None = None) -> np.ndarray:
    """value as a float array, broadcast to (size,) if size is given; finite and >= 0."""
    arr = numbers(name, value, "a number or an array of numbers")
    if size is not None:
        if arr.ndim == 0:
            arr = np.full(size, float(arr))
        elif arr.shape != (size,):
            raise ValueError(f"{name} must be a number or have shape ({size},), got shape {arr.shape}")
    if not np.all(np.isfinite(arr)) or np.any(arr < 0):
        raise ValueError(f"{name} must be finite and >= 0, got {value!r}")
    return arr


def positive(name: str, value) -> float:
    """value as a finite float > 0 (a single number)."""
    arr = numbers(name, value, "a number > 0")
    if arr.ndim != 0:
        raise ValueError(f"{name} must be a single number > 0, got {value!r}")
    x = float(arr)
    if not (np.isfinite(x) and x > 0):
        raise ValueError(f"{name} must be finite and > 0, got {value!r}")
    return x


def choice(name: str, value, allowed) -> str:
    """value if it is one of allowed."""
    try:
        ok = isinstance(value, str) and value in allowed
    except TypeError:
        ok = False
    if not ok:
        raise ValueError(f"{name} must be one of {tuple(allowed)}, got {value!r}")
    return value


def scalar(name: str, value) -> float:
    """value as a finite float >= 0 (a single number)."""
    arr = nonnegative(name, value)
    if arr.ndim != 0:
        raise ValueError(f"{name} must be a single number, got {value!r}")
    return float(arr)


def finite(name: str, value, unit: str | None = None) -> float:
    """value as a finite float of any sign (a single number; Python's or numpy's, not a bool);
    unit, if given, is named in the message: "<name> must be a finite number (<unit>), got ..."."""
    what = "a finite number" if unit is None else f"a finite number ({unit})"
    arr = numbers(name, value, what)
    if arr.ndim != 0 or not np.isfinite(arr):
        raise ValueError(f"{name} must be {what}, got {value!r}")
    return float(arr)


def flag(name: str, value, none: bool = False) -> bool | None:
    """value as a bool (Python's or numpy's; not 0, 1 or a string such as "no"); None too if none."""
    if none and value is None:
        return None
    if not isinstance(value, bool | np.bool_):
        raise ValueError(f"{name} must be True or False{' or None' if none else ''}, got {value!r}")
    return bool(value)


def integer(name: str, value, minimum: int = 0) -> int:
    """value as an int >= minimum (Python's or numpy's integers; not a bool, not a float)."""
    if isinstance(value, bool | np.bool_) or not isinstance(value, int | np.integer) or value < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value!r}")
    return int(value)


def string(what: str, value) -> str:
    """value if it is a non-empty string."""
    if not isinstance(value, str) or not value:
        raise ValueError(f"{what} must be a non-empty string, got {value!r}")
    return value


def check_model(model, what: str = "model") -> pin.Model:
    """model if it is a pinocchio.Model (not a wbc.Robot: pass its .model)."""
    if not isinstance(model, pin.Model):
        raise ValueError(f"{what} must be a pinocchio.Model, got {model!r}")
    return model


def output_file(name: str, value) -> Path:
    """value as the Path of a file to write: a str or os.PathLike, not a folder, in a folder that exists."""
    if not isinstance(value, str | os.PathLike) or not str(value):
        raise ValueError(f"{name} must be a file path (a str or os.PathLike), got {value!r}")
    path = Path(value)
    if path.is_dir():
        raise ValueError(f"{name} must be a file path, got the folder {str(path)!r}")
    if not path.parent.is_dir():
        raise ValueError(f"{name}: no such folder {str(path.parent)!r} to write {path.name!r} in")
    return path


def read_only(a: np.ndarray) -> np.ndarray:
    """A read-only view of a, for a property (a itself stays writable for its setter): a write
    into the view raises at once instead of bypassing the setter's checks."""
    view = a[:]
    view.flags.writeable = False
    return view


def same_sizes(a, b) -> bool:
    """Whether two robots have the same nq, nv and number of skeleton pairs (the arrays a task,
    a controller or a simulator built for one index on the other)."""
    return a is b or (a.nq, a.nv, len(a.skeleton.pairs)) == (b.nq, b.nv, len(b.skeleton.pairs))


def check_same_robot(task, state) -> None:
    """Raise ValueError naming the task unless the state is of a robot of the task's sizes (a task
    built for one robot and used in another's controller would index past the arrays)."""
    mine, theirs = task.robot, state.robot
    if not same_sizes(mine, theirs):
        raise ValueError(f"task {task.name!r} was built for robot {mine.name!r} (nq = {mine.nq}, nv = {mine.nv}) but "
                         f"is computed on a state of robot {theirs.name!r} (nq = {theirs.nq}, nv = {theirs.nv}); "
                         "build the task with the controller's robot")


def vector(name: str, value, size: int) -> np.ndarray:
    """value as a float array of shape (size,) with finite entries of any sign."""
    arr = numbers(name, value, f"{size} finite numbers")
    if arr.shape != (size,) or not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be {size} finite numbers, got {value!r}")
    return arr


@numba.njit(cache=True, error_model="numpy")
def _pose_into(T, R_out, p_out):  # pragma: no cover - compiled
    """R_out (3, 3), p_out (3,) = the rotation and translation of the homogeneous transform T
    (4, 4) and True if they are finite and the rotation is one (R^T R = I to 1e-6, det R > 0);
    else False with the outputs unchanged."""
    for i in range(3):
        if not np.isfinite(T[i, 3]):
            return False
        for j in range(3):
            if not np.isfinite(T[i, j]):
                return False
            s = -1.0 if i == j else 0.0
            for k in range(3):
                s += T[k, i] * T[k, j]
            if abs(s) > 1e-6:
                return False
    det = (T[0, 0] * (T[1, 1] * T[2, 2] - T[1, 2] * T[2, 1]) - T[0, 1] * (T[1, 0] * T[2, 2] - T[1, 2] * T[2, 0])
           + T[0, 2] * (T[1, 0] * T[2, 1] - T[1, 1] * T[2, 0]))
    if not det > 0.0:
        return False
    for i in range(3):
        p_out[i] = T[i, 3]
        for j in range(3):
            R_out[i, j] = T[i, j]
    return True


def pose_into(name: str, value, R_out: np.ndarray, p_out: np.ndarray) -> None:
    """Write the rotation (3, 3) and translation (3,) (m) of value, a pinocchio.SE3 with finite
    entries and a rotation matrix (R^T R = I within 1e-6, det R = +1), into R_out and p_out; else
    a ValueError naming it, the outputs unchanged. One read of the SE3 and one compiled check
    (about 1.4 us), for target updates inside a control loop."""
    if not isinstance(value, pin.SE3):
        raise ValueError(f"{name} must be a pinocchio.SE3, got {value!r}")
    if _pose_into(value.homogeneous, R_out, p_out):
        return
    R, p = value.rotation, value.translation
    if not (np.all(np.isfinite(p)) and np.all(np.isfinite(R))):
        raise ValueError(f"{name} must have a finite translation (m) and rotation, got {value!r}")
    raise ValueError(f"{name}.rotation must be a rotation matrix (R^T R = I within 1e-6, det R = +1), got {R.tolist()}")
