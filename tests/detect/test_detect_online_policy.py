"""The online detector with a makespan-optimal stopping policy = the policy's offline
evaluation (`preempt.analysis.stopping.apply`) on the same attempts' traces."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from builders import confident_scorer

from preempt.analysis import stopping
from preempt.analysis.zoo import build_traces
from preempt.data.store import Store
from preempt.detect.incremental import make_stepper
from preempt.detect.online import OnlineDetector, PaperRule, StepPolicy
from preempt.detect.rule import NEG, NONE, POS, DecisionRule
from preempt.detect.scorer import TorchScorer

RULE = DecisionRule()


def built_policy(dt: float) -> stopping.StoppingPolicy:
    """The rule of docs/stopping.md for overlapping durations: lo(t) moves with t."""
    durations = stopping.Durations(np.linspace(12.0, 40.0, 15), np.linspace(15.0, 45.0, 10))
    settings = stopping.Settings("any", None, 0.0, dt_s=dt, t_max_s=46.0)
    return stopping.build(durations, 40.0, settings)


def falling_band(dt: float, commit: float | None) -> stopping.StoppingPolicy:
    """Abort threshold falling from 1 to 0 over 30 s, so early outputs commit (if they
    may) and later ones abort: the commit latch decides which comes first."""
    n = 1500
    return stopping.StoppingPolicy(
        np.linspace(1.0, 0.0, n), np.full(n, np.inf), dt, 30.0, "any", commit
    )


def online_decisions(
    store: Store, scorer: TorchScorer, policy: StepPolicy, dt: float
) -> tuple[np.ndarray, np.ndarray]:
    det = OnlineDetector(make_stepper(scorer), RULE, policy=policy, sample_period_s=dt)
    codes, index = [], []
    for aid in range(store.n_attempts):
        det.run(store.ft[store.rows(aid)])
        codes.append({"Pos": POS, "Neg": NEG, None: NONE}[det.decision])
        index.append(det.decision_index)
    return np.array(codes), np.array(index)


@pytest.mark.parametrize(
    ("make", "seed", "scale", "expected"),
    [
        (built_policy, 0, 3.0, {NEG, NONE}),
        (lambda dt: falling_band(dt, 0.7), 3, 10.0, {NEG, POS}),
        (lambda dt: falling_band(dt, None), 3, 10.0, {NEG}),
    ],
)
def test_online_policy_equals_offline_apply(
    synthetic_store: Store,
    paper_net: dict[str, Any],
    params: dict[str, Any],
    make: Any,
    seed: int,
    scale: float,
    expected: set[int],
) -> None:
    dt = params["data"]["sample_period_s"]
    policy = make(dt)
    scorer = confident_scorer(paper_net, seed, scale)
    ids = np.arange(synthetic_store.n_attempts)
    traces = build_traces(synthetic_store, ids, scorer, RULE, "samples", dt)
    code, time_s = stopping.apply(policy, traces)
    online_code, online_index = online_decisions(synthetic_store, scorer, policy, dt)
    np.testing.assert_array_equal(online_code, code)
    decided = code != NONE
    np.testing.assert_array_equal(online_index[~decided], -1)
    # decision 0016: a decision at sample i is taken at (i + 1) x period
    np.testing.assert_allclose((online_index[decided] + 1) * dt, time_s[decided], atol=1e-9)
    assert set(code.tolist()) == expected
    assert np.unique(time_s[decided]).size > 1  # decided at varying times


def test_without_commit_a_pos_is_rechecked(
    synthetic_store: Store, paper_net: dict[str, Any], params: dict[str, Any]
) -> None:
    """The latch is the first decision: a commit (Pos) holds, and the same attempts are
    aborted later when the policy has no commit to latch."""
    dt = params["data"]["sample_period_s"]
    scorer = confident_scorer(paper_net, 3)
    committed, _ = online_decisions(synthetic_store, scorer, falling_band(dt, 0.7), dt)
    rechecked, _ = online_decisions(synthetic_store, scorer, falling_band(dt, None), dt)
    assert (committed == POS).any()
    assert (rechecked[committed == POS] == NEG).all()


def test_paper_rule_is_the_default(synthetic_store: Store, paper_net: dict[str, Any]) -> None:
    """No policy: the paper's threshold decides, as `PaperRule` given explicitly."""
    scorer = confident_scorer(paper_net, 6)
    rule = DecisionRule(threshold=0.6)
    for aid in range(synthetic_store.n_attempts):
        ft = synthetic_store.ft[synthetic_store.rows(aid)]
        default = OnlineDetector(make_stepper(scorer), rule).run(ft)
        explicit = OnlineDetector(
            make_stepper(scorer), rule, policy=PaperRule(0.6, False), sample_period_s=0.02
        ).run(ft)
        assert (default.decision, default.decision_index, default.decision_output) == (
            explicit.decision,
            explicit.decision_index,
            explicit.decision_output,
        )


def test_a_policy_needs_the_sample_period(paper_net: dict[str, Any]) -> None:
    with pytest.raises(ValueError, match="sample_period_s"):
        OnlineDetector(
            make_stepper(confident_scorer(paper_net, 0)), RULE, policy=PaperRule(0.9, False)
        )
