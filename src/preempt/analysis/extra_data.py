"""With against without extra training data, paired: stage `crossfit_extra`'s numbers.

Both cross-fits score the same training attempts out of fold and their fold ensembles the
same verification attempts, so every difference is paired: on training over a bootstrap
of the attempts (each its own cluster), on verification over the zoo's episode bootstrap.
The rule is the paper's (params `detect`): nothing is chosen, so the comparison is of the
models alone. Window and attempt AUCs of the out-of-fold traces come beside them.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from preempt.analysis import intervals
from preempt.analysis.select import Traces, crossing_grid
from preempt.detect.rule import DecisionRule


def paper_decisions(traces: Traces, rule: DecisionRule) -> tuple[np.ndarray, np.ndarray]:
    """(code, time) of the rule's threshold from its start on `traces` (the zoo's grid)."""
    grid = crossing_grid(traces, np.array([rule.threshold]), np.array([0]), rule.inclusive)
    return grid.code[0, 0], grid.time_s[0, 0]


def _draws(traces: Traces, rule: DecisionRule, w: np.ndarray) -> intervals.Draws:
    code, time = paper_decisions(traces, rule)
    return intervals.draws(w, traces.success, code, time, traces.duration_s)


def _same_attempts(a: Traces, b: Traces, what: str) -> None:
    if not np.array_equal(a.attempt_ids, b.attempt_ids):
        raise ValueError(f"{what}: the two cross-fits scored different attempts")


def compare(
    train: tuple[Traces, Traces],
    verification: tuple[Traces, Traces],
    rule: DecisionRule,
    weights: tuple[np.ndarray, np.ndarray],
    confidence: float,
) -> dict[str, Any]:
    """{training, verification}: the base's and the extra's Eq. 1 / replay with intervals
    and extra − base paired. `train` and `verification` are (base, extra) traces;
    `weights` the (training, verification) bootstrap multiplicities."""
    out: dict[str, Any] = {}
    for name, (base, extra), w in (
        ("training", train, weights[0]),
        ("verification", verification, weights[1]),
    ):
        _same_attempts(base, extra, name)
        d_base, d_extra = _draws(base, rule, w), _draws(extra, rule, w)
        out[name] = {
            "attempts": int(base.n),
            "base": intervals.summary(d_base, confidence),
            "extra": intervals.summary(d_extra, confidence),
            "extra_minus_base": intervals.paired(d_extra, d_base, confidence),
        }
    return out
