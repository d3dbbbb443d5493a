"""With against without more training signal, paired: the numbers of stages
`crossfit_extra` (extra real attempts) and `crossfit_pretrain` (pretraining on the
simulator's attempts).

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
    arm: str = "extra",
) -> dict[str, Any]:
    """{training, verification}: the base's and the `arm`'s Eq. 1 / replay with intervals
    and `arm` − base paired (key `ARM_minus_base`). `train` and `verification` are
    (base, arm) traces; `weights` the (training, verification) bootstrap multiplicities."""
    out: dict[str, Any] = {}
    for name, (base, other), w in (
        ("training", train, weights[0]),
        ("verification", verification, weights[1]),
    ):
        _same_attempts(base, other, name)
        d_base, d_other = _draws(base, rule, w), _draws(other, rule, w)
        out[name] = {
            "attempts": int(base.n),
            "base": intervals.summary(d_base, confidence),
            arm: intervals.summary(d_other, confidence),
            f"{arm}_minus_base": intervals.paired(d_other, d_base, confidence),
        }
    return out
