"""A time-dependent threshold θ(t), searched directly on the training makespan.

Where `preempt.analysis.stopping` derives its threshold curve from the durations, this
policy learns it: time since the attempt's first sample is cut into bins (params
`zoo.policies.timed_threshold.edges_s`), each bin has its own abort threshold on P(failure),
and an optional commit (the paper's Pos: P(success) above the rule's threshold ends the
watching). The thresholds are chosen by coordinate descent on Eq. 1 (derived, unit step:
the zoo's choice objective) over a grid: first the best constant, then each bin in turn,
a few rounds, a bin's value moving only on a strict improvement (ties keep it, so a bin
no attempt reaches keeps the constant).

Vectorised like `preempt.analysis.select`: each bin's first crossing for every grid
threshold comes from `crossing_grid` on that bin's rows alone (P(success) set to -1 so
the confidence is P(failure)); a policy's first abort is the earliest over bins.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from preempt.analysis import stopping
from preempt.analysis.select import Traces, crossing_grid, grid_makespan
from preempt.detect.rule import NEG, NONE, POS, first_crossings


@dataclass(frozen=True)
class TimedThreshold:
    """Abort iff P(failure) > thresholds[bin of t]; commit iff P(success) > commit."""

    edges_s: np.ndarray  # (B - 1,) ascending
    thresholds: np.ndarray  # (B,)
    commit_threshold: float | None

    def bins(self, t_s: np.ndarray) -> np.ndarray:
        return np.searchsorted(self.edges_s, t_s, side="right")

    def as_dict(self) -> dict[str, Any]:
        return {
            "edges_s": [float(x) for x in self.edges_s],
            "thresholds": [float(x) for x in self.thresholds],
            "commit_threshold": self.commit_threshold,
        }


def apply(policy: TimedThreshold, traces: Traces) -> tuple[np.ndarray, np.ndarray]:
    """(code, time) of every attempt under the policy."""
    p = traces.probs
    theta = policy.thresholds[policy.bins(traces.step_time_s)]
    c = policy.commit_threshold
    with np.errstate(invalid="ignore"):
        abort = p[:, 1] > theta
        commit = p[:, 0] > c if c is not None else np.zeros(p.shape[0], dtype=bool)
    return stopping.first_decisions(traces, abort, commit)


@dataclass(frozen=True)
class _Steps:
    """First crossing steps per bin and grid threshold (B, T, n) and the commit step (n,),
    `big` where none."""

    abort: np.ndarray
    commit: np.ndarray
    big: int


def _steps(traces: Traces, edges: np.ndarray, grid: np.ndarray, commit: float | None) -> _Steps:
    big = int(traces.lengths.max(initial=0)) + 1
    owner = np.searchsorted(edges, traces.step_time_s, side="right")
    per_bin = []
    for b in range(edges.size + 1):
        pf = np.where(owner == b, traces.probs[:, 1], np.nan)
        fake = Traces(
            probs=np.stack([np.full(pf.shape, -1.0), pf], axis=1),
            step_time_s=traces.step_time_s,
            offsets=traces.offsets,
            success=traces.success,
            duration_s=traces.duration_s,
            attempt_ids=traces.attempt_ids,
        )
        step = crossing_grid(fake, grid, np.array([0])).step[0]  # (T, n)
        per_bin.append(np.where(step >= 0, step, big))
    commit_step = np.full(traces.n, big)
    if commit is not None:
        enc = np.stack([traces.probs[:, 0], np.full(traces.probs.shape[0], -1.0)], axis=1)
        step, _ = first_crossings(enc, traces.offsets, commit)
        commit_step = np.where(step >= 0, step, big)
    return _Steps(np.stack(per_bin), commit_step, big)


def _decisions(
    abort_step: np.ndarray, steps: _Steps, traces: Traces
) -> tuple[np.ndarray, np.ndarray]:
    """(code, time) arrays (..., n) from first-abort steps (..., n)."""
    neg = (abort_step < steps.big) & (abort_step <= steps.commit)
    pos = ~neg & (steps.commit < steps.big)
    code = np.where(neg, NEG, np.where(pos, POS, NONE)).astype(np.int8)
    step = np.where(neg, abort_step, np.where(pos, steps.commit, 0))
    rows = np.minimum(traces.offsets[:-1] + step, max(traces.probs.shape[0] - 1, 0))
    time = np.where(
        code != NONE, traces.step_time_s[rows] if traces.probs.shape[0] else np.nan, np.nan
    )
    return code, time


def _descend(
    steps: _Steps, traces: Traces, weight: np.ndarray | None, rounds: int
) -> tuple[np.ndarray, float]:
    """Grid indices per bin and their makespan (module doc)."""
    s, dur = traces.success, traces.duration_s
    uniform = steps.abort.min(axis=0)  # (T, n): one threshold in every bin
    values = grid_makespan(*_decisions(uniform, steps, traces), s, dur, weight)
    j = np.full(steps.abort.shape[0], int(np.argmin(values)))
    best = float(values[j[0]])
    bins = np.arange(steps.abort.shape[0])
    for _ in range(rounds):
        moved = False
        for b in bins:
            others = steps.abort[bins != b, j[bins != b]]  # (B - 1, n)
            rest = others.min(axis=0) if others.size else np.full(traces.n, steps.big)
            cand = np.minimum(rest[None, :], steps.abort[b])  # (T, n)
            values = grid_makespan(*_decisions(cand, steps, traces), s, dur, weight)
            k = int(np.argmin(values))
            if values[k] < best - 1e-12:
                j[b], best, moved = k, float(values[k]), True
        if not moved:
            break
    return j, best


def search(
    traces: Traces,
    edges_s: np.ndarray,
    grid: np.ndarray,
    commit_options: list[float | None],
    rounds: int,
    weight: np.ndarray | None = None,
) -> tuple[TimedThreshold, float]:
    """The best θ(t) (and commit option) on the weighted attempts, with its makespan."""
    edges = np.asarray(edges_s, dtype=np.float64)
    if edges.size and (np.diff(edges) <= 0).any():
        raise ValueError("timed threshold edges must rise")
    best: tuple[TimedThreshold, float] | None = None
    for commit in commit_options:
        steps = _steps(traces, edges, grid, commit)
        j, value = _descend(steps, traces, weight, rounds)
        if best is None or value < best[1]:
            best = (TimedThreshold(edges, grid[j], commit), value)
    assert best is not None
    return best
