"""The zoo's best detector: the lowest training score, kept only if its paired training
interval against the reference's paper rule lies below 0 (`analysis.zoo._guarded`)."""

from __future__ import annotations

from typing import Any

import numpy as np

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
