"""Expected time to absorption of any retry graph (`ChainSpec`), numerically and symbolically.

Two time models, both from the fundamental matrix N = (I - Q)^-1 (Grinstead & Snell,
Theorem 11.5, as in the paper's Materials & Methods):

- **Discrete time (the paper's chain).** Time runs in steps of `step_s` seconds. A state
  with mean dwell d > 0 gets a self-loop 1 - step/d (a geometric dwell of mean d/step
  steps); a state with dwell 0 (Run) still takes one step per visit. The makespan is
  step * (N 1)[start], exactly the paper's t = N c. This is where the "1 +" of Eq. 1 and
  Eq. 9 comes from: one step per visit of Run.
- **Continuous time (a Markov jump process).** Q is the embedded jump chain (no
  self-loops); N[start] counts visits, and the makespan is sum_j N[start, j] * dwell_j.
  Run costs nothing.

For d >= step both give discrete = continuous + step * E[visits of zero-dwell states].

Numerics. Only the states reachable from the start enter the system. Whether an episode
ends with certainty is decided on the graph (every reachable state must reach an
absorbing one along edges of probability > 0), not from a condition number, so a chain
that merely ends rarely (success 1e-13 per attempt) is solved, not called singular. Up
to `EXACT_MAX_STATES` reachable transient states, states are eliminated one by one with
the Grassmann-Taksar-Heyman rule: the diagonal 1 - q_kk is computed as the sum of the
probabilities of leaving k, never by a subtraction, so every step adds and multiplies
non-negative numbers and the result is accurate to rounding whatever the condition
number. Larger graphs use a sparse LU factorisation (`scipy.sparse.linalg.splu`, the same
diagonal) and are refused, with the reason, where its condition estimate exceeds
`MAX_CONDITION`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sparse
import sympy as sp
from scipy.sparse import csgraph
from scipy.sparse import linalg as splinalg
from sympy.polys.matrices import DomainMatrix

from preempt.makespan.params import MakespanInputError, check_time
from preempt.makespan.spec import ChainSpec
from preempt.numfmt import sci

#: Up to this many reachable transient states: exact elimination (O(n^3), 0.1 s at 300).
EXACT_MAX_STATES = 300
#: A sparse solve is refused above this 1-norm condition estimate (its relative error
#: could exceed ~1e-4).
MAX_CONDITION = 1e12


@dataclass(frozen=True)
class Solution:
    """What the fundamental matrix says about an episode started in `spec.start`."""

    transient: tuple[str, ...]
    absorbing: tuple[str, ...]
    visits: np.ndarray  # expected visits of each transient state (embedded jump chain)
    absorption: dict[str, float]  # probability of ending in each absorbing state
    continuous_s: float  # expected time to absorption, jump-process form
    discrete_s: float  # expected time to absorption, the paper's discrete-time chain
    step_s: float

    def visits_of(self, state: str) -> float:
        return float(self.visits[self.transient.index(state)])


@dataclass(frozen=True)
class _System:
    """The embedded jump chain on the transient states reachable from the start."""

    keep: np.ndarray  # indices into spec.transient of the reachable states
    q: sparse.csr_array  # transitions among them
    r: sparse.csr_array  # transitions from them to each absorbing state
    dwell: np.ndarray  # their mean dwell times
    start: int  # the start's position in `keep`

    @property
    def exits(self) -> np.ndarray:
        """P(absorbed at the next jump) from each state."""
        return np.asarray(self.r.sum(axis=1)).ravel()


def _system(spec: ChainSpec) -> _System:
    """Q, R and dwell times restricted to where an episode can go; error if it can loop
    forever (a reachable state from which no absorbing state is reachable)."""
    spec.check_numeric()
    t_idx = {s.name: i for i, s in enumerate(spec.transient)}
    a_idx = {s.name: i for i, s in enumerate(spec.absorbing)}
    n, m = len(t_idx), len(a_idx)
    inner = [(t_idx[e.src], t_idx[e.dst], float(e.prob)) for e in spec.edges if e.dst in t_idx]
    outer = [(t_idx[e.src], a_idx[e.dst], float(e.prob)) for e in spec.edges if e.dst in a_idx]
    q = _sparse(inner, (n, n))
    r = _sparse(outer, (n, m))
    start = t_idx[spec.start]
    keep = np.sort(csgraph.breadth_first_order(q, start, return_predecessors=False))
    q, r = q[keep][:, keep], r[keep]
    ends = _reaches(q, np.asarray(r.sum(axis=1)).ravel() > 0)
    if not ends.all():
        names = [spec.transient[i].name for i in keep[~ends]]
        raise MakespanInputError(
            f"I - Q is singular: {_few(names)} can be reached from {spec.start!r} but never "
            "reach an absorbing state (an episode could run forever); check that a success "
            "path has probability > 0"
        )
    dwell = np.array([float(spec.transient[i].dwell) for i in keep])
    return _System(keep, q, r, dwell, int(np.searchsorted(keep, start)))


def _sparse(entries: list[tuple[int, int, float]], shape: tuple[int, int]) -> sparse.csr_array:
    """A CSR matrix of (row, column, value) with duplicates summed and zeros dropped."""
    arr = np.array(entries, dtype=float).reshape(-1, 3)
    rows, cols = arr[:, 0].astype(int), arr[:, 1].astype(int)
    out = sparse.csr_array((arr[:, 2], (rows, cols)), shape=shape)
    out.eliminate_zeros()
    return out


def _reaches(q: sparse.csr_array, targets: np.ndarray) -> np.ndarray:
    """Which states can reach a `targets` state along positive transitions (themselves too).

    Breadth-first search backwards (on Q transposed) from a virtual node n that leads to
    every target.
    """
    n = q.shape[0]
    t = np.flatnonzero(targets)
    virtual = sparse.csr_array((np.ones(t.size), (np.zeros(t.size, dtype=int), t)), shape=(1, n))
    graph = sparse.hstack([sparse.vstack([q.T, virtual]), sparse.csr_array((n + 1, 1))])
    found = np.zeros(n + 1, dtype=bool)
    found[csgraph.breadth_first_order(graph.tocsr(), n, return_predecessors=False)] = True
    return found[:n]


def _few(names: list[str], limit: int = 5) -> str:
    shown = ", ".join(repr(x) for x in names[:limit])
    return f"states {shown}" + (f" and {len(names) - limit} more" if len(names) > limit else "")


class _Fundamental:
    """Products with N = (I - Q)^-1 for a chain whose every state reaches absorption.

    `exits[i]` is P(absorbed at the next jump from i); rows of Q plus exits sum to 1, and
    the diagonal 1 - Q_ii is taken as their sum off the diagonal (see the module
    docstring). Self-loops in Q are therefore implied, never subtracted.
    """

    def __init__(self, q: sparse.csr_array, exits: np.ndarray) -> None:
        off = sparse.csr_array(q - sparse.diags_array(q.diagonal()))
        off.eliminate_zeros()
        self.size = off.shape[0]
        self._exits = np.asarray(exits, dtype=float)
        self._dense = off.toarray() if self.size <= EXACT_MAX_STATES else None
        self._lu = None if self._dense is not None else self._factor(off)

    def _factor(self, off: sparse.csr_array) -> splinalg.SuperLU:
        diag = self._exits + np.asarray(off.sum(axis=1)).ravel()
        a = sparse.csc_array(sparse.diags_array(diag) - off)
        try:
            lu = splinalg.splu(a)
        except RuntimeError as err:  # "exactly singular": probabilities that underflow
            raise MakespanInputError(f"the chain cannot be solved: {err}") from err
        inverse = splinalg.LinearOperator(
            a.shape, matvec=lu.solve, rmatvec=lambda x: lu.solve(x, trans="T"), dtype=float
        )
        cond = float(splinalg.norm(a, 1) * splinalg.onenormest(inverse))
        if not np.isfinite(cond) or cond > MAX_CONDITION:
            raise MakespanInputError(
                f"the chain's {self.size} reachable transient states form an ill-conditioned "
                f"system (condition number about {cond:.1e} > {sci(MAX_CONDITION)}): some "
                "states are left for an absorbing state so rarely per visit that the sparse "
                "solver for large graphs cannot give a reliable answer in double precision; "
                f"graphs of at most {EXACT_MAX_STATES} reachable transient states are solved "
                "exactly"
            )
        return lu

    def row(self, i: int) -> np.ndarray:
        """N[i, :]: expected visits of every state from state i."""
        if self._lu is not None:
            e = np.zeros(self.size)
            e[i] = 1.0
            return np.asarray(self._lu.solve(e, trans="T"))
        # Eliminate i last: its equation then reads N[i, :] * d_i = x_i.
        order = np.r_[np.arange(i), np.arange(i + 1, self.size), i]
        perm = np.empty(self.size, dtype=int)
        perm[order] = np.arange(self.size)
        a = self._dense[np.ix_(order, order)]
        _, d, x = _eliminate(a, self._exits[order], np.eye(self.size))
        return (x[-1] / d[-1])[perm]

    def times(self, b: np.ndarray) -> np.ndarray:
        """N b (e.g. b = R[:, target]: the probability of ending in target from each state)."""
        if self._lu is not None:
            return np.asarray(self._lu.solve(np.asarray(b, dtype=float)))
        a, d, x = _eliminate(self._dense, self._exits, np.asarray(b, dtype=float)[:, None])
        y = np.empty(self.size)
        for k in range(self.size - 1, -1, -1):
            y[k] = (x[k, 0] + a[k, k + 1 :] @ y[k + 1 :]) / d[k]
        return y


def _eliminate(
    a: np.ndarray, exits: np.ndarray, x: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Gaussian elimination of y = x + A y in state order, GTH style (no subtractions).

    `a` holds the off-diagonal transition probabilities. Eliminating state k folds every
    path through k into the rows after it: a_ij += a_ik a_kj / d_k, exits_i and x_i
    likewise, with d_k = 1 - a_kk computed as exits_k + sum_{j>k} a_kj. Returns the
    eliminated `a` (its upper triangle is what back-substitution needs), d and x.
    """
    a, e, x = a.copy(), exits.astype(float).copy(), x.astype(float).copy()
    n = len(a)
    d = np.empty(n)
    for k in range(n):
        rest = slice(k + 1, None)
        d[k] = e[k] + a[k, rest].sum()
        if not d[k] > 0:
            raise MakespanInputError(
                "the probability of leaving some state underflows to 0 in double precision; "
                "the chain cannot be solved (probabilities far below 1e-300?)"
            )
        f = a[rest, k] / d[k]
        a[rest, rest] += np.outer(f, a[k, rest])
        e[rest] += f * e[k]
        x[rest] += np.outer(f, x[k])
    return a, d, x


def _finite(sol: Solution, what: str) -> Solution:
    """`sol` unless a number of it overflowed (then a clear error, not an inf)."""
    numbers = [sol.continuous_s, sol.discrete_s, *sol.absorption.values()]
    if not (np.all(np.isfinite(numbers)) and np.all(np.isfinite(sol.visits))):
        raise MakespanInputError(
            f"the {what} is beyond the range of double precision (expected visits about "
            f"{float(np.max(sol.visits)):.1e}): the chain almost never ends"
        )
    return sol


def _short_dwells(spec: ChainSpec, step_s: float) -> None:
    """Dwell times below the step cannot be a geometric number of steps: an error."""
    check_time("step_s", step_s, allow_zero=True)
    names = [s.name for s in spec.transient if 0 < float(s.dwell) < step_s]
    if names:
        raise MakespanInputError(
            f"dwell times of {names} are shorter than the time step {step_s} s; the "
            "discrete-time chain cannot represent them (use a smaller step_s)"
        )


def solve(spec: ChainSpec, step_s: float = 1.0) -> Solution:
    """Expected visits, absorption probabilities and time to absorption of a numeric chain."""
    system = _system(spec)
    _short_dwells(spec, step_s)
    kept = _Fundamental(system.q, system.exits).row(system.start)
    visits = np.zeros(len(spec.transient))
    visits[system.keep] = kept
    absorption = system.r.T @ kept
    # Absorption is certain (checked on the graph): a sum off 1 is rounding, removed here.
    absorption = absorption / absorption.sum()
    continuous = float(kept @ system.dwell)
    discrete = continuous + step_s * float(kept[system.dwell == 0].sum())
    sol = Solution(
        transient=tuple(s.name for s in spec.transient),
        absorbing=tuple(s.name for s in spec.absorbing),
        visits=visits,
        absorption={s.name: float(p) for s, p in zip(spec.absorbing, absorption, strict=True)},
        continuous_s=continuous,
        discrete_s=discrete,
        step_s=step_s,
    )
    return _finite(sol, "expected time to absorption")


def solve_discrete_by_steps(spec: ChainSpec, step_s: float = 1.0) -> float:
    """t_Run = step * (N 1)[Run] with N from the self-loop chain: the paper's own recipe.

    The discrete-time Q has self-loops 1 - step/d on states with dwell d > 0 (scaling
    their other transitions by step/d); this checks `solve` without its shortcut.
    """
    system = _system(spec)
    _short_dwells(spec, step_s)
    leave = np.where(system.dwell > 0, step_s / np.where(system.dwell > 0, system.dwell, 1.0), 1.0)
    q = sparse.csr_array(sparse.diags_array(leave) @ system.q + sparse.diags_array(1.0 - leave))
    n = _Fundamental(q, system.exits * leave)
    return float(step_s * n.row(system.start).sum())


def conditional_solution(spec: ChainSpec, target: str, step_s: float = 1.0) -> Solution:
    """The chain conditioned on ending in absorbing state `target` (Doob h-transform).

    With h_i = P(absorbed in target | start in i), the conditioned chain has
    Q'_ij = Q_ij h_j / h_i; dwell times are unchanged because an exponential dwell is
    independent of where the jump goes. Its time to absorption is E[makespan | target].
    """
    absorbing = [s.name for s in spec.absorbing]
    if target not in absorbing:
        raise MakespanInputError(f"{target!r} is not an absorbing state of {spec.name!r}")
    system = _system(spec)
    _short_dwells(spec, step_s)
    r_t = system.r[:, [absorbing.index(target)]].toarray().ravel()
    # Where h > 0 is a property of the graph; the solve gives its values there.
    keep = _reaches(system.q, r_t > 0)
    if not keep[system.start]:
        raise MakespanInputError(f"{target!r} is never reached from {spec.start!r}")
    h = _Fundamental(system.q, system.exits).times(r_t)[keep]
    if not np.all(np.isfinite(h) & (h > 0)):
        raise MakespanInputError(
            f"P(ending in {target!r}) from some states is below double precision, so the "
            "chain conditioned on it cannot be formed"
        )
    scale = sparse.diags_array(1.0 / h)
    qc = sparse.csr_array(scale @ system.q[keep][:, keep] @ sparse.diags_array(h))
    start = int(np.flatnonzero(keep).tolist().index(system.start))
    visits_c = _Fundamental(qc, r_t[keep] / h).row(start)
    dk = system.dwell[keep]
    continuous = float(visits_c @ dk)
    discrete = continuous + step_s * float(visits_c[dk == 0].sum())
    full_visits = np.zeros(len(spec.transient))
    full_visits[system.keep[keep]] = visits_c
    sol = Solution(
        transient=tuple(s.name for s in spec.transient),
        absorbing=(target,),
        visits=full_visits,
        absorption={target: 1.0},
        continuous_s=continuous,
        discrete_s=discrete,
        step_s=step_s,
    )
    return _finite(sol, f"expected time to absorption given {target!r}")


# -- symbolic ------------------------------------------------------------------------------
def symbolic_matrices(spec: ChainSpec) -> tuple[sp.Matrix, sp.Matrix, list[sp.Expr]]:
    """Embedded-chain Q and R and the dwell times, as sympy objects."""
    t_names = [s.name for s in spec.transient]
    a_names = [s.name for s in spec.absorbing]
    q = sp.zeros(len(t_names), len(t_names))
    r = sp.zeros(len(t_names), len(a_names))
    for e in spec.edges:
        i = t_names.index(e.src)
        p = sp.sympify(e.prob)
        if e.dst in t_names:
            q[i, t_names.index(e.dst)] += p
        else:
            r[i, a_names.index(e.dst)] += p
    dwell = [sp.sympify(s.dwell) for s in spec.transient]
    return q, r, dwell


def _exact_solve(a: sp.Matrix, b: sp.Matrix) -> sp.Matrix:
    """Solve a x = b exactly over the field of rational functions in the chain's symbols.

    sympy's DomainMatrix keeps every entry a canonical fraction of polynomials, which is
    orders of magnitude faster than `Matrix.LUsolve` followed by `simplify`.
    """
    da = DomainMatrix.from_Matrix(a).to_field()
    db = DomainMatrix.from_Matrix(b)
    domain = da.domain.unify(db.domain)
    x = da.convert_to(domain).lu_solve(db.convert_to(domain))
    return x.to_Matrix()


def symbolic_time(spec: ChainSpec, step: sp.Expr | float | None = None) -> sp.Expr:
    """t_start from the fundamental matrix, symbolically.

    `step=None` gives the continuous-time (jump process) form. Otherwise the paper's
    discrete-time chain is built with self-loops 1 - step/d and t = step * (N 1)[start]
    is solved exactly as the paper describes (no shortcut through the embedded chain).
    """
    q, _, dwell = symbolic_matrices(spec)
    m = len(dwell)
    start = [s.name for s in spec.transient].index(spec.start)
    if step is None:
        t = _exact_solve(sp.eye(m) - q, sp.Matrix(dwell))
        return sp.factor(t[start])
    h = sp.sympify(step)
    qd = sp.zeros(m, m)
    for i, d in enumerate(dwell):
        if d == 0:
            qd[i, :] = q[i, :]
        else:
            stay = 1 - h / d
            qd[i, :] = q[i, :] * (1 - stay)
            qd[i, i] += stay
    t = _exact_solve(sp.eye(m) - qd, sp.ones(m, 1) * h)
    return sp.factor(t[start])


def symbolic_absorption(spec: ChainSpec, target: str) -> sp.Expr:
    """P(absorbed in `target`) from the start state, symbolically (B = N R)."""
    q, r, _ = symbolic_matrices(spec)
    a_names = [s.name for s in spec.absorbing]
    start = [s.name for s in spec.transient].index(spec.start)
    b = _exact_solve(sp.eye(q.shape[0]) - q, r[:, a_names.index(target)])
    return sp.factor(b[start])
