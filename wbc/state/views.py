"""Views into pinocchio's Data, taken once so that compiled kernels read what pinocchio wrote.

``data.J``, ``data.M``, ``data.g``, ``data.nle`` and ``data.dJ`` are Eigen matrices that the
bindings return as numpy views. The joint placements ``data.oMi`` are a std::vector of SE3, which
Python reads one placement at a time (about 1.5 us each on these machines, more than the whole
pair evaluation). Each SE3 is 12 contiguous doubles (rotation column-major, then translation) and
the vector's elements are equally spaced, so :func:`placements` views all of them as one
(njoints, 12) array, after checking that layout against the bindings' own per-element views.
"""

from __future__ import annotations

import ctypes

import numpy as np
import pinocchio as pin


def _address(a: np.ndarray) -> int:
    return a.__array_interface__["data"][0]


def placements(data: pin.Data, njoints: int) -> np.ndarray | None:
    """A (njoints, 12) float64 view of data.oMi (row j: R[:, 0], R[:, 1], R[:, 2], p), or None
    when the memory is not laid out that way (the caller then copies the placements)."""
    rot = [data.oMi[j].rotation for j in range(njoints)]
    trans = [data.oMi[j].translation for j in range(njoints)]
    base = _address(rot[0])
    stride = _address(rot[1]) - base if njoints > 1 else 96
    item = np.dtype(np.float64).itemsize
    if stride < 12 * item or stride % item:
        return None
    for j in range(njoints):
        if (_address(rot[j]) != base + j * stride or _address(trans[j]) != base + j * stride + 9 * item
                or rot[j].flags["OWNDATA"] or not rot[j].flags["F_CONTIGUOUS"]):
            return None
    buf = (ctypes.c_char * (stride * (njoints - 1) + 12 * item)).from_address(base)
    view = np.ndarray((njoints, 12), dtype=np.float64, buffer=buf, strides=(stride, item))
    for j in range(njoints):
        if not (np.array_equal(view[j, :9].reshape(3, 3).T, rot[j]) and np.array_equal(view[j, 9:], trans[j])):
            return None
    return view


def copy_placements(data: pin.Data, out: np.ndarray) -> None:
    """out (njoints, 12) = data.oMi in the layout of :func:`placements`, one placement at a time."""
    for j in range(out.shape[0]):
        M = data.oMi[j]
        out[j, :9] = M.rotation.T.ravel()
        out[j, 9:] = M.translation
