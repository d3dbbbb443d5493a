"""The zoo's best detector: the lowest training score, kept only if its paired training
interval against the reference's paper rule lies below 0 (`analysis.zoo._guarded`)."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from preempt.analysis import zoo
from preempt.analysis.intervals import Draws

ZOO = {"reference": "paper_fcn", "policies": {"bootstrap": {"confidence": 0.95}}}
ATTEMPTS = list(range(10))


def _draws(point: float, noise: np.ndarray) -> Draws:
    return Draws(eq1_s=point, eq1_draws=point + noise, replay_s=point, replay_draws=point + noise)


def _choice(gain_s: float, spread_s: float) -> tuple[list[Any], dict[str, Any], dict[str, Any]]:
    """A reference row (paper rule, 60 s) and a candidate `gain_s` faster on training,
    whose paired replicates differ from the reference's by N(-gain, spread)."""
    rng = np.random.default_rng(0)
    base = rng.normal(0, 5, 500)
    ref_row = {"model": "paper_fcn@ensemble", "rule": "paper", "training_score_s": 60.0}
    cand_row = {"model": "gru@ensemble", "rule": "stop", "training_score_s": 60.0 - gain_s}
    entry = {"validation_attempts": ATTEMPTS}
    choice = [(ref_row, entry), (cand_row, {"validation_attempts": ATTEMPTS})]
    train = {
        "paper_fcn@ensemble": {"paper_rule": _draws(60.0, base)},
        "gru@ensemble": {"stop": _draws(60.0 - gain_s, base + rng.normal(0, spread_s, 500))},
    }
    return choice, train, cand_row


def test_a_clear_training_gain_keeps_the_candidate() -> None:
    choice, train, cand = _choice(gain_s=5.0, spread_s=1.0)
    best, info = zoo._guarded(cand, choice, train, ZOO)
    assert best is cand and info is not None and info["kept"]
    assert info["training_vs_reference"]["eq1"]["ci_s"][1] < 0


def test_a_gain_within_the_noise_falls_back_to_the_reference() -> None:
    choice, train, cand = _choice(gain_s=1.0, spread_s=6.0)
    best, info = zoo._guarded(cand, choice, train, ZOO)
    assert best is not None and (best["model"], best["rule"]) == ("paper_fcn@ensemble", "paper")
    assert info is not None and not info["kept"] and info["candidate"]["model"] == "gru@ensemble"


def test_entries_on_other_attempts_are_not_paired() -> None:
    choice, train, cand = _choice(gain_s=1.0, spread_s=6.0)
    choice[1] = (cand, {"validation_attempts": ATTEMPTS[:5]})
    best, info = zoo._guarded(cand, choice, train, ZOO)
    assert best is cand and info is not None and info["training_vs_reference"] is None


def _band_case() -> tuple[Any, Any, np.ndarray]:
    """Ten episodes of four attempts, three thresholds of random decisions; at the last
    only episode 0's successes are not Neg, so replicates without it are infeasible."""
    from types import SimpleNamespace

    from preempt.analysis.select import Grid
    from preempt.detect.rule import NEG, NONE, POS

    rng = np.random.default_rng(4)
    n = 40
    success = rng.random(n) < 0.7
    success[0] = True
    code = rng.choice(np.array([POS, NEG, NONE], dtype=np.int8), size=(1, 3, n))
    code[0, 2] = np.where(success & (np.arange(n) >= 4), NEG, code[0, 2])
    when = np.where(code == NEG, rng.uniform(1, 20, size=code.shape), np.nan)
    grid = Grid(np.array([0.5, 0.7, 0.9]), np.array([0]), np.zeros(code.shape, int), code, when)
    traces = SimpleNamespace(success=success, duration_s=rng.uniform(20, 60, n))
    w = zoo.intervals.weights(np.repeat(np.arange(10), 4), 300, 7)
    return grid, traces, w


def test_the_band_is_the_percentile_of_eq1_over_the_replicates() -> None:
    from preempt.analysis.select import grid_makespan

    grid, traces, w = _band_case()
    band = zoo.offset0_band(grid, traces, w, 0.9)
    s, dur = traces.success, traces.duration_s
    point = grid_makespan(grid.code, grid.time_s, s, dur)[0]
    for t in range(3):  # direct: Eq. 1 of every replicate, inf where undefined, kept
        per = np.array([grid_makespan(grid.code[0, t], grid.time_s[0, t], s, dur, r) for r in w])
        per = np.where(np.isfinite(per), per, np.inf)
        lo, hi = np.quantile(per, [0.05, 0.95], method="inverted_cdf")
        assert band["lo"][t] == pytest.approx(lo, rel=1e-12)
        assert (band["hi"][t] is None) if np.isinf(hi) else band["hi"][t] == pytest.approx(hi)
        if np.isfinite(point[t]):  # brackets the point curve where it is defined
            assert band["lo"][t] <= point[t] and (
                band["hi"][t] is None or point[t] <= band["hi"][t]
            )
    assert band["hi"][2] is None  # infeasible replicates kept: the upper bound is infinite
    assert band["confidence"] == 0.9 and band["replicates"] == 300
    assert zoo.offset0_band(grid, traces, w, 0.9) == band  # deterministic
    ones = zoo.offset0_band(grid, traces, np.ones((3, s.size)), 0.9)  # the same Eq. 1 form
    assert ones["lo"] == pytest.approx(list(point)) == ones["hi"]
