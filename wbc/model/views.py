"""Views into pinocchio's Data, taken once so that compiled kernels read what pinocchio wrote.

``data.J``, ``data.M``, ``data.g``, ``data.nle`` and ``data.dJ`` are Eigen matrices that the
bindings return as numpy views. The joint placements ``data.oMi`` and the body velocities and
accelerations ``data.v``, ``data.a_gf`` are std::vectors of SE3 or Motion, which Python reads one
element at a time (about 1.5 us per placement on these machines, more than the whole pair
evaluation). Each element is contiguous doubles (SE3: rotation column-major, then translation;
Motion: linear, then angular) and the vector's elements are equally spaced, so :func:`placements`
and :func:`motions` view all of them as one (njoints, 12) or (njoints, 6) array, after checking
that layout, and the values, against the bindings' own per-element views.
"""

from __future__ import annotations

import ctypes

import numpy as np
import pinocchio as pin

_ITEM = np.dtype(np.float64).itemsize


def _address(a: np.ndarray) -> int:
    return a.__array_interface__["data"][0]


def _view(pieces: list[list[np.ndarray]], width: int) -> np.ndarray | None:
    """A (n, width) float64 view over n equally spaced elements, pieces[j] the bindings' views of
    element j's consecutive parts (each contiguous, in memory order), or None if the memory is not
    laid out so."""
    n = len(pieces)
    base = _address(pieces[0][0])
    stride = _address(pieces[1][0]) - base if n > 1 else width * _ITEM
    if stride < width * _ITEM or stride % _ITEM:
        return None
    for j, parts in enumerate(pieces):
        at = base + j * stride
        for part in parts:
            if _address(part) != at or part.flags["OWNDATA"] or not (part.flags["F_CONTIGUOUS"]
                                                                      or part.flags["C_CONTIGUOUS"]):
                return None
            at += part.size * _ITEM
    buf = (ctypes.c_char * (stride * (n - 1) + width * _ITEM)).from_address(base)
    view = np.ndarray((n, width), dtype=np.float64, buffer=buf, strides=(stride, _ITEM))
    for j, parts in enumerate(pieces):
        if not np.array_equal(view[j], np.concatenate([p.ravel(order="F") for p in parts])):
            return None
    return view


def _view_or_buffer(view: np.ndarray | None, shape: tuple[int, int]) -> tuple[np.ndarray, bool]:
    return (view, True) if view is not None else (np.zeros(shape), False)


def placements(data: pin.Data, njoints: int) -> tuple[np.ndarray, bool]:
    """(X, viewed): X (njoints, 12) float64 is a view of data.oMi (row j: R[:, 0], R[:, 1],
    R[:, 2], p) if viewed, else a buffer for :func:`copy_placements` (the memory is not laid out
    that way)."""
    return _view_or_buffer(_view([[data.oMi[j].rotation, data.oMi[j].translation] for j in range(njoints)], 12),
                           (njoints, 12))


def motions(vector, njoints: int) -> tuple[np.ndarray, bool]:
    """(A, viewed): A (njoints, 6) float64 is a view of a std::vector of Motion such as data.v or
    data.a_gf (row j: linear, angular) if viewed, else a buffer for :func:`copy_motions`."""
    return _view_or_buffer(_view([[vector[j].linear, vector[j].angular] for j in range(njoints)], 6), (njoints, 6))


def copy_placements(data: pin.Data, out: np.ndarray) -> None:
    """out (njoints, 12) = data.oMi in the layout of :func:`placements`, one placement at a time."""
    for j in range(out.shape[0]):
        M = data.oMi[j]
        out[j, :9] = M.rotation.T.ravel()
        out[j, 9:] = M.translation


def copy_motions(vector, out: np.ndarray) -> None:
    """out (njoints, 6) = a std::vector of Motion in the layout of :func:`motions`."""
    for j in range(out.shape[0]):
        out[j] = vector[j].vector
