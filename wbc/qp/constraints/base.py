"""The interface of the QPs' constraints: rows over the joint quantity the QP bounds, from its state.

The torque QP's decision variables are x = (tau (nv,), then the slack columns of its constraints
in order): torques and slacks. A constraint writes its rows over y = (qdd (nv,), the slacks), the
accelerations being what barrier and limit rows bound: l <= G y <= u. The problem substitutes
qdd = M^-1 (tau + tau_ext - h) once for all rows (:class:`wbc.qp.problem.TorqueQP`), and checks
the summation torque against the rows in acceleration space, so a tick where nothing binds needs
neither M^-1 nor the torque rows. The velocity QP (:class:`wbc.kinematic.KinematicController`)
takes the same constraints with rows over y = x = (v (nv,), the slacks), filled from its
:class:`wbc.kinematic.KinematicState`.

Each constraint owns its slack columns (``slacks``, 0 for hard rows), each penalised in the cost
by ``slack_weight``/2 s^2 (None: the QP's default, ``QPSettings.slack_weight``) and bounded below
by 0, so that relaxing one constraint's rows relaxes no other's.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np

from wbc.checks import positive


@dataclass(frozen=True)
class QPContext:
    """Where one constraint's variables are: the nv joint columns first, then its own slack
    columns ``slack`` to ``slack + slacks - 1`` (slack is -1 when it owns none)."""

    nv: int
    slack: int
    slacks: int


class Constraint:
    """A block of rows l <= G y <= u over y = (qdd or v, slacks) (see the module docstring).

    A constraint has a ``name`` (it appears in the diagnostics), a fixed number of ``rows`` and of
    ``slacks`` (its own slack columns, 0 or more), and ``slack_weight`` (> 0, or None for the
    QP's default); ``fill(state, ctx, G, l, u)`` writes its rows for the tick: G (rows, n) over
    every variable of the QP, l and u (rows,), in m/s^2 or rad/s^2 in the torque QP, m/s or rad/s
    in the velocity QP (use -inf/inf for an inactive row). ``bounds(state, lb, ub)`` may tighten
    the box bounds lb <= x <= ub (n,) in place. Rows that must always be feasible should own a
    slack (``slacks = 1``) and use its column ``ctx.slack``, which the cost penalises.
    """

    name: str = "constraint"
    rows: int = 0
    slacks: int = 0
    #: what the own columns are: "slack" (a row's relaxation, reported in QPInfo.slacks) or "force"
    #: (a variable of the problem, such as the contact forces, not reported as a relaxation)
    kind: str = "slack"
    slack_weight: float | None = None
    _key: tuple = ()
    _args: tuple = ()

    def bound_arguments(self, state, ctx: QPContext, G, l, u) -> tuple:
        """``self.arguments(state, ctx, G, l, u)``, built once per (ctx, state, G, l, u): the arrays
        of one State and one QP keep their identity, so a compiled kernel's arguments are bound
        once and reused every tick."""
        key = (ctx, state, G, l, u)
        if len(self._key) != 5 or any(a is not b for a, b in zip(self._key, key, strict=True)):
            self._key, self._args = key, self.arguments(state, ctx, G, l, u)
        return self._args

    def arguments(self, state, ctx: QPContext, G, l, u) -> tuple:
        """The arguments of this constraint's kernel (for :meth:`bound_arguments`)."""
        raise NotImplementedError

    def fill(self, state, ctx: QPContext, G, l, u) -> None:
        """Write this block's rows for the tick."""

    def bounds(self, state, lb, ub) -> None:
        """Tighten the box bounds of x = (tau or v, slacks) in place (default: none)."""


@dataclass(frozen=True)
class Layout:
    """Where the constraints of one QP sit, in their order.

    Attributes:
        n: the QP's variables, nv joint columns and every constraint's slack columns.
        rows: the QP's rows, every constraint's.
        row_slices: the rows of each constraint, by name.
        slack_columns: the slack columns of each constraint that owns some, by name.
        contexts: the :class:`QPContext` of each constraint, in order.
        weights: (n - nv,) the cost of each slack column.
        relaxations: the names of the constraints whose own columns are slacks (kind "slack"),
            the ones QPInfo.slacks reports; a "force" constraint's columns are variables.
        spans: (name, first, end) of each of those constraints' columns: slack_columns as tuples,
            derived from it.
    """

    n: int
    rows: int
    row_slices: dict[str, slice]
    slack_columns: dict[str, slice]
    contexts: tuple[QPContext, ...]
    weights: np.ndarray
    relaxations: tuple[str, ...] = ()
    spans: tuple[tuple[str, int, int], ...] = field(init=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "spans", tuple((name, c.start, c.stop) for name, c in self.slack_columns.items()
                                                if name in self.relaxations))

    @property
    def no_slacks(self) -> Mapping[str, float]:
        """Every slack-owning constraint's slack 0, by name (read-only): a tick without a solve."""
        return MappingProxyType(dict.fromkeys(self.relaxations, 0.0))

    def slacks(self, x: np.ndarray) -> dict[str, float]:
        """The largest slack of each constraint that owns some, by name, at x (n,) (one list of x:
        cheaper per solved tick than numpy's max per constraint)."""
        xs = x.tolist()
        return {name: xs[a] if b == a + 1 else max(xs[a:b]) for name, a, b in self.spans}


def user_constraints(constraints) -> list[Constraint]:
    """The ``constraints`` argument of a QP as a list, each a :class:`Constraint` with rows and
    slacks integers >= 0 and slack_weight None or > 0 (a ValueError names the entry)."""
    try:
        constraints = list(constraints)
    except TypeError:
        raise ValueError(f"constraints must be a list of wbc.qp.constraints.Constraint objects, "
                         f"got {constraints!r}") from None
    for k, c in enumerate(constraints):
        if not (isinstance(c, Constraint) and isinstance(getattr(c, "rows", None), int) and c.rows >= 0):
            raise ValueError(f"constraints[{k}] must be a wbc.qp.constraints.Constraint with rows >= 0, got {c!r}")
        if not (isinstance(c.slacks, int) and not isinstance(c.slacks, bool) and c.slacks >= 0):
            raise ValueError(f"constraints[{k}].slacks must be an integer >= 0 (its slack columns), got {c.slacks!r}")
        if c.slack_weight is not None:
            positive(f"constraints[{k}].slack_weight (None or a number > 0)", c.slack_weight)
    return constraints


def layout(constraints: Sequence[Constraint], nv: int, slack_weight: float) -> Layout:
    """The rows of the constraints in order, then x = (nv joint columns, the slack columns of the
    constraints in order), each slack costing the constraint's slack_weight or else
    ``slack_weight``; the names must be distinct (ValueError)."""
    names = [c.name for c in constraints]
    if len(set(names)) != len(names):
        raise ValueError(f"constraints must have distinct names, got {names}")
    row_slices, slack_columns, contexts, weights = {}, {}, [], []
    r, col = 0, nv
    for c in constraints:
        row_slices[c.name] = slice(r, r + c.rows)
        r += c.rows
        if c.slacks:
            slack_columns[c.name] = slice(col, col + c.slacks)
        contexts.append(QPContext(nv, col if c.slacks else -1, c.slacks))
        col += c.slacks
        weights += [slack_weight if c.slack_weight is None else float(c.slack_weight)] * c.slacks
    relaxations = tuple(c.name for c in constraints if c.slacks and c.kind == "slack")
    return Layout(col, r, row_slices, slack_columns, tuple(contexts), np.array(weights, dtype=float), relaxations)
