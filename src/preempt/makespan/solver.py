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
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import sympy as sp

from preempt.makespan.params import MakespanInputError
from preempt.makespan.spec import ChainSpec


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


def _matrices(spec: ChainSpec) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    spec.check_numeric()
    t_idx = {s.name: i for i, s in enumerate(spec.transient)}
    a_idx = {s.name: i for i, s in enumerate(spec.absorbing)}
    q = np.zeros((len(t_idx), len(t_idx)))
    r = np.zeros((len(t_idx), len(a_idx)))
    for e in spec.edges:
        i = t_idx[e.src]
        if e.dst in t_idx:
            q[i, t_idx[e.dst]] += float(e.prob)
        else:
            r[i, a_idx[e.dst]] += float(e.prob)
    dwell = np.array([float(s.dwell) for s in spec.transient])
    return q, r, dwell


def fundamental_matrix(q: np.ndarray) -> np.ndarray:
    """N = (I - Q)^-1, with a clear error where absorption is not certain."""
    m = np.eye(len(q)) - q
    cond = np.linalg.cond(m)
    if not np.isfinite(cond) or cond > 1e12:
        raise MakespanInputError(
            "I - Q is singular: some transient states never reach an absorbing state "
            "(an episode could run forever); check that a success path has probability > 0"
        )
    return np.linalg.inv(m)


def solve(spec: ChainSpec, step_s: float = 1.0) -> Solution:
    """Expected visits, absorption probabilities and time to absorption of a numeric chain."""
    if not np.isfinite(step_s) or step_s < 0:
        raise MakespanInputError(f"step_s = {step_s!r}: must be a finite time >= 0")
    q, r, dwell = _matrices(spec)
    n = fundamental_matrix(q)
    start = [s.name for s in spec.transient].index(spec.start)
    visits = n[start]
    absorption = visits @ r
    short = (dwell > 0) & (dwell < step_s)
    if np.any(short):
        names = [s.name for s, bad in zip(spec.transient, short, strict=True) if bad]
        raise MakespanInputError(
            f"dwell times of {names} are shorter than the time step {step_s} s; the "
            "discrete-time chain cannot represent them (use a smaller step_s)"
        )
    continuous = float(visits @ dwell)
    discrete = continuous + step_s * float(visits[dwell == 0].sum())
    return Solution(
        transient=tuple(s.name for s in spec.transient),
        absorbing=tuple(s.name for s in spec.absorbing),
        visits=visits,
        absorption={s.name: float(p) for s, p in zip(spec.absorbing, absorption, strict=True)},
        continuous_s=continuous,
        discrete_s=discrete,
        step_s=step_s,
    )


def discrete_time_matrix(spec: ChainSpec, step_s: float = 1.0) -> np.ndarray:
    """The paper's discrete-time Q with self-loops 1 - step/d (numeric; for checks)."""
    q, _, dwell = _matrices(spec)
    stay = np.where(dwell > 0, 1.0 - step_s / np.where(dwell > 0, dwell, 1.0), 0.0)
    return q * (1.0 - stay)[:, None] + np.diag(stay)


def solve_discrete_by_steps(spec: ChainSpec, step_s: float = 1.0) -> float:
    """t_Run = step * (N 1)[Run] with N from the self-loop chain: the paper's own recipe."""
    n = fundamental_matrix(discrete_time_matrix(spec, step_s))
    start = [s.name for s in spec.transient].index(spec.start)
    return float(step_s * n[start].sum())


def conditional_solution(spec: ChainSpec, target: str, step_s: float = 1.0) -> Solution:
    """The chain conditioned on ending in absorbing state `target` (Doob h-transform).

    With h_i = P(absorbed in target | start in i), the conditioned chain has
    Q'_ij = Q_ij h_j / h_i; dwell times are unchanged because an exponential dwell is
    independent of where the jump goes. Its time to absorption is E[makespan | target].
    """
    q, r, dwell = _matrices(spec)
    absorbing = [s.name for s in spec.absorbing]
    if target not in absorbing:
        raise MakespanInputError(f"{target!r} is not an absorbing state of {spec.name!r}")
    n = fundamental_matrix(q)
    h = n @ r[:, absorbing.index(target)]
    start = [s.name for s in spec.transient].index(spec.start)
    if h[start] <= 0:
        raise MakespanInputError(f"{target!r} is never reached from {spec.start!r}")
    keep = h > 0
    hk = h[keep]
    qc = q[np.ix_(keep, keep)] * hk[None, :] / hk[:, None]
    nc = fundamental_matrix(qc)
    names = tuple(s.name for s, k in zip(spec.transient, keep, strict=True) if k)
    sc = names.index(spec.start)
    visits_c = nc[sc]
    dk = dwell[keep]
    continuous = float(visits_c @ dk)
    discrete = continuous + step_s * float(visits_c[dk == 0].sum())
    full_visits = np.zeros(len(spec.transient))
    full_visits[keep] = visits_c
    return Solution(
        transient=tuple(s.name for s in spec.transient),
        absorbing=(target,),
        visits=full_visits,
        absorption={target: 1.0},
        continuous_s=continuous,
        discrete_s=discrete,
        step_s=step_s,
    )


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
    from sympy.polys.matrices import DomainMatrix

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
