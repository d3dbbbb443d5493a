"""`preempt.detect.bounded` (issue 28): scoring memory bounded by construction, the same
probabilities as one call, and outputs that are not finite refused."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
import torch

from preempt.detect.bounded import BoundedScorer, ScoringError, bytes_per_window
from preempt.detect.scorer import PeriodicScorer, untrained_scorer

WINDOW = 20
#: the scoring budget of the 9 M-parameter test (bytes)
BUDGET = 96 << 20


def _gru(hidden: int = 8, layers: int = 1, window: int = WINDOW):
    net = {
        "_target_": "preempt.models.recurrent.GRUClassifier",
        "in_channels": 6,
        "window": window,
        "hidden": hidden,
        "layers": layers,
    }
    return untrained_scorer(net, seed=1, logit_scale=5.0)


def _stream(n: int) -> np.ndarray:
    return np.random.default_rng(0).normal(size=(n, 6)).astype(np.float32)


def test_the_estimate_grows_with_the_model() -> None:
    small, big = bytes_per_window(_gru(8)), bytes_per_window(_gru(64, 2))
    assert 0 < small < big
    assert big == 4 * WINDOW * (6 + 8 * 64 * 2 + 2)  # channels, GRU gates and output, logits


@pytest.mark.parametrize("period", [1, 3])
def test_pieces_give_the_probabilities_of_one_call(period: int) -> None:
    inner = _gru() if period == 1 else PeriodicScorer(_gru(), period)
    ft = _stream(200)
    whole = inner.stream_probs(ft)
    bounded = BoundedScorer(inner, budget_bytes=7 * bytes_per_window(inner))
    assert bounded.per_call == 7
    np.testing.assert_allclose(bounded.stream_probs(ft), whole, rtol=1e-6, atol=1e-7)
    windows = np.stack([ft[i : i + WINDOW].T for i in range(30)])
    np.testing.assert_allclose(
        bounded.window_probs(windows), inner.window_probs(windows), rtol=1e-6, atol=1e-7
    )


def test_a_model_within_the_budget_is_called_once() -> None:
    inner = _gru()
    calls: list[int] = []
    original = inner.stream_probs
    inner.stream_probs = lambda ft: calls.append(len(ft)) or original(ft)  # type: ignore[method-assign]
    BoundedScorer(inner).stream_probs(_stream(500))
    assert calls == [500]


def test_non_finite_outputs_are_refused() -> None:
    inner = _gru()
    with torch.no_grad():
        inner.model.out.weight.fill_(float("inf"))
    with pytest.raises(ScoringError, match="not finite"):
        BoundedScorer(inner).stream_probs(_stream(60))


@pytest.mark.slow
def test_a_9m_parameter_gru_scores_within_the_budget() -> None:
    """The red team's model (hidden 1000, 2 layers; 9 M parameters, registry-valid) on 40
    windows of 350 samples with a 96 MB budget (4 windows a call): the scoring adds less
    than twice the budget to the process's peak (one call of all 40 adds about four times
    the budget: 80 windows in one call added 780 MB here)."""
    code = f"""
import numpy as np
from preempt.detect.bounded import BoundedScorer
from preempt.detect.scorer import untrained_scorer
def peak():
    status = open('/proc/self/status').read().splitlines()
    return int([x for x in status if x.startswith('VmHWM:')][0].split()[1]) * 1024
net = {{"_target_": "preempt.models.recurrent.GRUClassifier", "in_channels": 6,
       "window": 350, "hidden": 1000, "layers": 2}}
inner = untrained_scorer(net)
assert sum(p.numel() for p in inner.model.parameters()) > 9_000_000
ft = np.random.default_rng(0).normal(size=(350 + 39, 6)).astype(np.float32)
before = peak()
assert BoundedScorer(inner, budget_bytes={BUDGET}).stream_probs(ft).shape == (40, 2)
print("added", peak() - before)
"""
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=900, check=True
    )
    added = int(out.stdout.split("added")[-1])
    assert added < 2 * BUDGET
