"""A QP's answer from a guessed active set, verified by its KKT conditions (the first step of
both QPs' solve, :mod:`wbc.qp.path`).

Along a trajectory the rows (velocity dampers, barriers, joint rows) and bounds that bind change
little from one tick to the next. Given a guess (which rows sit at their bound l or u, which
variables at lb or ub), the equality-constrained problem

    min 1/2 x^T H x + g^T x   s.t.  C_A x = b_A,  x_B = their bounds

is solved exactly (Cholesky of H over the free variables, then of the Schur complement
S = C_A H_ff^-1 C_A^T of the active rows). Its solution is the QP's optimum if and only if it is
primal feasible (every row and bound, to ``tol``) and dual feasible (the multipliers of rows at
their lower bound >= 0, at their upper bound <= 0, and each bound's multiplier, the reduced
gradient, of the sign that holds the variable in the box): for a convex QP the KKT conditions are
sufficient, so an answer from here is the optimum whatever the guess. A guess that fails is
repaired (:func:`refine`): all violated constraints added, else all multipliers of the wrong sign
freed, at most ``steps`` times; then, from the guess again, one constraint at a time (the most
violated, else the most wrong multiplier), at most ``steps`` times; an active row that depends on
the others is dropped. The work is bounded by that many factorisations of at most n unknowns per
guess, and a guess still not right is given up: the caller then asks its QP solver. The guesses
(:class:`ActiveSetGuess`) are the active sets of the two previous ticks and the rows and bounds a
start point (the caller's unconstrained answer) violates.
"""

from __future__ import annotations

import numba
import numpy as np

from wbc.bound import bind
from wbc.linalg import cholesky, cholesky_solve, solve_spd

LOWER, FREE, UPPER = -1, 0, 1  #: the state of a row or variable in a guess


OK, SINGULAR, CHANGED = 0, 1, 2  #: kkt_point's verdicts
GUESSES = ("previous", "earlier", "violated")  #: the guesses in the order tried, by the index guesses returns


@numba.njit(cache=True, error_model="numpy")
def kkt_point(H, g, C, l, u, lb, ub, row_act, box_act, tol, x, new_rows, new_box, bulk, iw, fw):  # pragma: no cover
    """x (n,): the KKT point of the guess (row_act (m,), box_act (n,): LOWER, FREE, UPPER), and
    its verdict (returned): OK (primal and dual feasible to tol: the QP's optimum), SINGULAR (more
    active rows than free variables, or H not positive definite on them), or CHANGED with the
    repaired guess in new_rows, new_box (equal to row_act, box_act on entry): an active row that
    depends on the active rows before it (on the free variables) freed; else the violated rows
    and bounds made active (bulk: all, else the most violated); else the constraints whose
    multiplier has the wrong sign freed (bulk: all, else the most wrong). A variable or row whose
    bounds coincide takes a multiplier of either sign. One function: numba compiles each
    function in about 0.3 s, and this one in 4 s on an empty cache (0.2 s from the cache).
    iw (n + m,) int and fw (5 n^2 + 6 n,) are scratch (:func:`workspace`): it allocates nothing."""
    n, m = H.shape[0], C.shape[0]
    free = iw[:n]
    nf = 0
    for i in range(n):
        if box_act[i] == LOWER:
            x[i] = lb[i]
        elif box_act[i] == UPPER:
            x[i] = ub[i]
        else:
            free[nf] = i
            nf += 1
    act = iw[n:n + m]
    k = 0
    for r in range(m):
        if row_act[r] != FREE:
            act[k] = r
            k += 1
    if k > nf:
        return SINGULAR
    nn = n * n
    Hf = fw[:nf * nf].reshape((nf, nf))
    L = fw[nn:nn + nf * nf].reshape((nf, nf))
    W = fw[2 * nn:2 * nn + k * nf].reshape((k, nf))  # row c: H_ff^-1 C_f[c]^T
    S = fw[3 * nn:3 * nn + k * k].reshape((k, k))
    Ls = fw[4 * nn:4 * nn + k * k].reshape((k, k))
    o = 5 * nn
    rf, z, col, out = fw[o:o + nf], fw[o + n:o + n + nf], fw[o + 2 * n:o + 2 * n + nf], fw[o + 3 * n:o + 3 * n + nf]
    rhs, lam = fw[o + 4 * n:o + 4 * n + k], fw[o + 5 * n:o + 5 * n + k]  # rf: g_f + H_fb x_b
    for a in range(nf):
        i = free[a]
        for b in range(nf):
            Hf[a, b] = H[i, free[b]]
        s = g[i]
        for j in range(n):
            if box_act[j] != FREE:
                s += H[i, j] * x[j]
        rf[a] = s
    L[:] = 0.0
    if not solve_spd(Hf, rf, L, z):  # z = H_ff^-1 r_f
        return SINGULAR
    for c in range(k):
        r = act[c]
        for a in range(nf):
            col[a] = C[r, free[a]]
        cholesky_solve(L, col, out)
        W[c] = out
        s = l[r] if row_act[r] == LOWER else u[r]
        for j in range(n):
            if box_act[j] != FREE:
                s -= C[r, j] * x[j]
        for a in range(nf):
            s += C[r, free[a]] * z[a]
        rhs[c] = s
    for c in range(k):
        for d in range(k):
            s = 0.0
            for a in range(nf):
                s += C[act[c], free[a]] * W[d, a]
            S[c, d] = s
    lam[:] = 0.0
    if k:
        Ls[:] = 0.0
        j = cholesky(S, Ls, 1e-12)  # a row that depends on the ones before it is dropped
        if j >= 0:
            new_rows[act[j]] = FREE
            return CHANGED
        cholesky_solve(Ls, rhs, lam)
    for a in range(nf):
        s = -z[a]
        for c in range(k):
            s += W[c, a] * lam[c]
        x[free[a]] = s
    # infeasible: the violated constraints become active (bulk: all, else the most violated);
    # else the multipliers of the wrong sign are freed (bulk: all, else the most wrong)
    worst, wr, wi, side, verdict = tol, -1, -1, FREE, OK
    for r in range(m):
        if row_act[r] != FREE or (l[r] == -np.inf and u[r] == np.inf):  # an empty row is never violated
            continue
        s = 0.0
        for j in range(n):
            s += C[r, j] * x[j]
        e, sd = (l[r] - s, LOWER) if l[r] - s > s - u[r] else (s - u[r], UPPER)
        if e > tol:
            verdict = CHANGED
            if bulk:
                new_rows[r] = sd
            elif e > worst:
                worst, wr, wi, side = e, r, -1, sd
    for i in range(n):
        if box_act[i] != FREE:
            continue
        e, sd = (lb[i] - x[i], LOWER) if lb[i] - x[i] > x[i] - ub[i] else (x[i] - ub[i], UPPER)
        if e > tol:
            verdict = CHANGED
            if bulk:
                new_box[i] = sd
            elif e > worst:
                worst, wr, wi, side = e, -1, i, sd
    if verdict == OK:
        for c in range(k):  # C x >= l has lambda >= 0, C x <= u lambda <= 0
            r = act[c]
            if u[r] - l[r] <= tol:
                continue
            e = -lam[c] if row_act[r] == LOWER else lam[c]
            if e > tol:
                verdict = CHANGED
                if bulk:
                    new_rows[r] = FREE
                elif e > worst:
                    worst, wr, wi, side = e, r, -1, FREE
        for i in range(n):
            if box_act[i] == FREE or ub[i] - lb[i] <= tol:
                continue
            s = g[i]  # the reduced gradient (H x + g - C_A^T lambda)_i: the bound's multiplier
            for j in range(n):
                s += H[i, j] * x[j]
            for c in range(k):
                s -= C[act[c], i] * lam[c]
            e = -s if box_act[i] == LOWER else s
            if e > tol:
                verdict = CHANGED
                if bulk:
                    new_box[i] = FREE
                elif e > worst:
                    worst, wr, wi, side = e, -1, i, FREE
    if not bulk:
        if wr >= 0:
            new_rows[wr] = side
        elif wi >= 0:
            new_box[wi] = side
    return verdict


@numba.njit(cache=True, error_model="numpy")
def refine(H, g, C, l, u, lb, ub, row_act, box_act, tol, x, steps, bulk, work):  # pragma: no cover - compiled
    """From the guess (row_act, box_act, changed in place), up to ``steps`` repairs of
    :func:`kkt_point` until its KKT point is the optimum (then x holds it), with the scratch
    ``work`` of :func:`workspace`. Returns the repairs made, -1 if none found it."""
    new_rows, new_box, iw, fw = work
    new_rows[:] = row_act
    new_box[:] = box_act
    for step in range(steps + 1):
        verdict = kkt_point(H, g, C, l, u, lb, ub, row_act, box_act, tol, x, new_rows, new_box, bulk, iw, fw)
        if verdict == OK:
            return step
        if verdict == SINGULAR:
            return -1
        row_act[:] = new_rows
        box_act[:] = new_box
    return -1


def workspace(n: int, m: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The scratch of :func:`refine` for n variables and m rows: the repaired guess (m,), (n,) and
    kkt_point's integer (n + m,) and real (5 n^2 + 6 n,) buffers."""
    return (np.zeros(m, dtype=np.int64), np.zeros(n, dtype=np.int64), np.zeros(n + m, dtype=np.int64),
            np.zeros(5 * n * n + 6 * n))


@numba.njit(cache=True, error_model="numpy")
def active_of(x, C, l, u, lb, ub, tol, row_act, box_act):  # pragma: no cover - compiled
    """The guess that x (n,) suggests: each row and variable at its bound (to tol) or free."""
    for r in range(C.shape[0]):
        if l[r] == -np.inf and u[r] == np.inf:  # an empty row (a pair beyond d_start): free
            row_act[r] = FREE
            continue
        s = 0.0
        for j in range(x.shape[0]):
            s += C[r, j] * x[j]
        row_act[r] = LOWER if s - l[r] <= tol else UPPER if u[r] - s <= tol else FREE
    for i in range(x.shape[0]):
        box_act[i] = LOWER if x[i] - lb[i] <= tol else UPPER if ub[i] - x[i] <= tol else FREE


@numba.njit(cache=True, error_model="numpy")
def violated_by(x, C, l, u, lb, ub, row_act, box_act):  # pragma: no cover - compiled
    """The guess that a point outside the feasible set suggests: the rows and bounds it violates
    at the bound it violates, the rest free."""
    for r in range(C.shape[0]):
        if l[r] == -np.inf and u[r] == np.inf:
            row_act[r] = FREE
            continue
        s = 0.0
        for j in range(x.shape[0]):
            s += C[r, j] * x[j]
        row_act[r] = LOWER if s < l[r] else UPPER if s > u[r] else FREE
    for i in range(x.shape[0]):
        box_act[i] = LOWER if x[i] < lb[i] else UPPER if x[i] > ub[i] else FREE


class ActiveSetGuess:
    """The last active set of one QP of fixed shape (n variables, m rows) and the guesses tried
    on the next one (module docstring). The rows may stand for different constraints from tick to
    tick (the damper's rows are the pairs within d_i): each row's key (``keys`` (m,), -1 for an
    empty row) names what it stands for, and the previous active set is carried over by key.

    Args:
        n, m: the QP's variables and rows. keys: how many distinct row keys there are.
        tol: the feasibility and multiplier tolerance of the check. steps: the most repairs of a
            guess all constraints at once (:func:`refine`; some active sets change by many joint
            bounds from one tick to the next, as the dual Panda's), each one factorisation; then
            as many one constraint at a time.
    """

    def __init__(self, n: int, m: int, keys: int, tol: float = 1e-9, steps: int = 16):
        self.tol, self.steps = float(tol), int(steps)
        self.n_keys = int(keys)  #: how many distinct row keys the guess carries over
        self.row_act = np.zeros(m, dtype=np.int64)
        self.box_act = np.zeros(n, dtype=np.int64)
        self._rows, self._box = np.zeros(m, dtype=np.int64), np.zeros(n, dtype=np.int64)
        self._key_act = np.zeros(max(keys, 1), dtype=np.int64)  # by key: LOWER, FREE or UPPER
        self._key_act2, self._box_act2 = self._key_act.copy(), self.box_act.copy()  # the tick before
        self.x = np.zeros(n)
        self.known = 0  #: how many previous active sets are held (0, 1 or 2)
        self._work = workspace(n, m)
        self._problem: tuple = ()  # the problem's arrays the bound arguments hold
        self._bound = None
        self._compile()

    def _compile(self) -> None:
        """Compile (or load from numba's cache) the kernels now, not on the first binding tick."""
        H, g, C = np.eye(2), np.zeros(2), np.ones((1, 2))
        l, u, lb, ub = np.zeros(1), np.ones(1), -np.ones(2), np.ones(2)
        rows, box, x = np.zeros(1, dtype=np.int64), np.zeros(2, dtype=np.int64), np.zeros(2)
        refine(H, g, C, l, u, lb, ub, rows, box, 1e-9, x, 1, False, workspace(2, 1))
        active_of(x, C, l, u, lb, ub, 1e-9, rows, box)
        violated_by(x, C, l, u, lb, ub, rows, box)
        carry(rows, np.zeros(1, dtype=np.int64), np.zeros(1, dtype=np.int64), box, box)
        keys = np.zeros(1, dtype=np.int64)
        keep(keys, rows, box, rows.copy(), box.copy(), keys.copy(), keys.copy(), box.copy())
        guesses_bound(bind((H, g, C, l, u, lb, ub, keys, x, rows.copy(), box.copy(), keys.copy(), keys.copy(),
                            box.copy(), rows, box, x.copy(), 1e-9, 1, workspace(2, 1))), 2)

    def solve(self, H, g, C, l, u, lb, ub, keys, start: np.ndarray) -> str | None:
        """self.x = the QP's optimum if the previous tick's active set, the one of the tick before
        it (a motion that alternates between two active sets, as tasks with gain 1 against a pair
        inside d_s make it), both carried to this tick's rows by their keys, or the one ``start``
        (n,) (a point outside the feasible set, e.g. the least-squares answer) violates, passes
        the KKT check after at most ``steps`` repairs of every constraint at once (the guesses in
        that order), or else after at most ``steps`` repairs one constraint at a time; returns
        which guess ("previous", "earlier", "violated") or None (x undefined); x is finite. One compiled call
        (:func:`guesses`), its arguments bound once per problem (the arrays keep their identity)."""
        p = self._problem
        if not (p and p[0] is H and p[1] is g and p[2] is C and p[3] is l and p[4] is u and p[5] is lb
                and p[6] is ub and p[7] is keys and p[8] is start):
            problem = self._problem = (H, g, C, l, u, lb, ub, keys, start)
            self._bound = bind((*problem, self.row_act, self.box_act, self._key_act, self._key_act2, self._box_act2,
                                self._rows, self._box, self.x, self.tol, self.steps, self._work))
        which = guesses_bound(self._bound, self.known)
        if which < 0:
            return None
        self.known = min(self.known + 1, 2)
        return GUESSES[which]

    def polish(self, x, H, g, C, l, u, lb, ub, keys, tol: float) -> bool:
        """From the active set of a solution x that a solver found to accuracy tol, the exact
        optimum into self.x (True) through the same repairs as :meth:`solve`; False: x's active set
        is kept as it is for the next tick."""
        for bulk in (True, False):
            active_of(x, C, l, u, lb, ub, tol, self._rows, self._box)
            if refine(H, g, C, l, u, lb, ub, self._rows, self._box, self.tol, self.x, self.steps, bulk,
                      self._work) >= 0:
                self._keep(keys)
                return True
        active_of(x, C, l, u, lb, ub, tol, self._rows, self._box)
        self._keep(keys)
        return False

    def _keep(self, keys) -> None:
        keep(keys, self._rows, self._box, self.row_act, self.box_act, self._key_act, self._key_act2, self._box_act2)
        self.known = min(self.known + 1, 2)

    def forget(self) -> None:
        """No active set to carry over (the last tick had none)."""
        self.known = 0


@numba.njit(cache=True, error_model="numpy")
def keep(keys, rows, box, row_act, box_act, key_act, key_act2, box_act2):  # pragma: no cover - compiled
    """The accepted guess (rows, box) becomes the last active set (row_act, box_act, and by key
    key_act); the one before moves to key_act2, box_act2."""
    key_act2[:] = key_act
    box_act2[:] = box_act
    row_act[:] = rows
    box_act[:] = box
    key_act[:] = FREE
    for r in range(keys.shape[0]):
        if keys[r] >= 0:
            key_act[keys[r]] = rows[r]


@numba.njit(cache=True, error_model="numpy")
def carry(rows, keys, key_act, box_prev, box):  # pragma: no cover - compiled
    """rows (m,) = the previous state of the constraint each row's key names (FREE for empty
    rows), box = box_prev."""
    for r in range(rows.shape[0]):
        rows[r] = key_act[keys[r]] if keys[r] >= 0 else FREE
    box[:] = box_prev


@numba.njit(cache=True, error_model="numpy")
def guesses(H, g, C, l, u, lb, ub, keys, start, row_act, box_act, key_act, key_act2, box_act2, rows, box, x, tol, steps,
            work, known):  # pragma: no cover - compiled
    """The guesses of :meth:`ActiveSetGuess.solve` in one call: with bulk repairs, then one at a
    time, the previous active set (known >= 1), the earlier one (known >= 2), the rows start
    violates, each :func:`refine`d; the first that reaches a finite optimum (x) is kept
    (:func:`keep`). Returns its index in GUESSES, or -1."""
    for bulk in (True, False):
        for which in range(3):
            if which == 0:
                if known < 1:
                    continue
                carry(rows, keys, key_act, box_act, box)
            elif which == 1:
                if known < 2:
                    continue
                carry(rows, keys, key_act2, box_act2, box)
            else:
                violated_by(start, C, l, u, lb, ub, rows, box)
            if refine(H, g, C, l, u, lb, ub, rows, box, tol, x, steps, bulk, work) >= 0 and finite(x):
                keep(keys, rows, box, row_act, box_act, key_act, key_act2, box_act2)
                return which
    return -1


@numba.njit(cache=True, error_model="numpy", no_cpython_wrapper=True)
def finite(x):  # pragma: no cover - compiled
    """Whether every entry of x is finite (a KKT check passes NaN: its comparisons are false)."""
    for i in range(x.shape[0]):
        if not np.isfinite(x[i]):
            return False
    return True


@numba.njit(cache=True, error_model="numpy")
def guesses_bound(b, known):  # pragma: no cover - compiled
    """:func:`guesses` with its arguments but ``known`` bound in b (:func:`wbc.bound.bind`)."""
    return guesses(*b.args, known)

