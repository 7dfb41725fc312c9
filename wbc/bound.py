"""Arguments bound once to a compiled kernel: one handle per call instead of many arrays.

numba's dispatcher types and unboxes every argument of every call, about 0.07 us per array (48
bytes of transient memory each), so a kernel of twenty arrays costs 1.5 us per call before it
computes anything. The arrays a tick reads and writes (a State's, a task's, a QP's) keep their
identity from tick to tick, so they can be bound once: :func:`bind` puts a tuple of them into a
numba structure, :class:`Bound`, whose one argument costs about 0.7 us however many arrays it
holds. A kernel reads them back with ``b.args``. Bind only arrays that keep their identity (write
into them; do not replace them) and scalars that do not change; pass the others per call.
"""

from __future__ import annotations

import numba
from numba.core import types
from numba.experimental import structref

__all__ = ["Bound", "BoundType", "bind"]


@structref.register
class BoundType(types.StructRef):
    """The numba type of :class:`Bound`: one field, ``args``, a tuple."""

    def preprocess_fields(self, fields):
        """The fields' types without literal values (one compiled kernel for every binding)."""
        return tuple((name, types.unliteral(typ)) for name, typ in fields)


class Bound(structref.StructRefProxy):
    """A tuple of a kernel's arguments, ``args``, bound once (see the module docstring); made by
    :func:`bind`."""


structref.define_proxy(Bound, BoundType, ["args"])


@numba.njit(cache=True)
def bind(args):  # pragma: no cover - compiled
    """A :class:`Bound` holding the tuple ``args`` (made in compiled code, so that its constructor
    is loaded from numba's cache, not compiled in every process)."""
    return Bound(args)
