"""The decision rule on hand-made probability traces."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from preempt.detect.rule import (
    NEG,
    NONE,
    POS,
    DecisionRule,
    DetectConfigError,
    crossing_codes,
    first_crossing,
    first_crossings,
    step_code,
)


def trace(*rows: tuple[float, float]) -> np.ndarray:
    return np.array(rows, dtype=np.float64).reshape(-1, 2)


def test_first_crossing_pos_and_neg() -> None:
    t = trace((0.5, 0.5), (0.8, 0.2), (0.95, 0.05), (0.02, 0.98))
    assert first_crossing(t, 0.9) == (2, POS)
    t = trace((0.5, 0.5), (0.3, 0.7), (0.05, 0.95), (0.99, 0.01))
    assert first_crossing(t, 0.9) == (2, NEG)


def test_threshold_exactly_equal_depends_on_comparison() -> None:
    t = trace((0.5, 0.5), (0.1, 0.9), (0.05, 0.95))
    assert first_crossing(t, 0.9, inclusive=False) == (2, NEG)  # "exceeds": 0.9 is not > 0.9
    assert first_crossing(t, 0.9, inclusive=True) == (1, NEG)


def test_crossing_at_the_last_step() -> None:
    t = trace(*([(0.6, 0.4)] * 9 + [(0.91, 0.09)]))
    assert first_crossing(t, 0.9) == (9, POS)


def test_never_crossing_and_empty_trace() -> None:
    assert first_crossing(trace(*([(0.89, 0.11)] * 20)), 0.9) == (-1, NONE)
    assert first_crossing(np.empty((0, 2)), 0.9) == (-1, NONE)


def test_nan_never_crosses() -> None:
    t = trace((np.nan, np.nan), (np.nan, np.nan), (0.95, 0.05))
    assert first_crossing(t, 0.9) == (2, POS)
    assert first_crossing(trace((np.nan, np.nan)), 0.9) == (-1, NONE)


def test_ties_between_classes() -> None:
    # both over the threshold: the larger wins; an exact tie decides nothing at that step
    assert first_crossing(trace((0.5, 0.5), (0.7, 0.6)), 0.55) == (1, POS)
    assert first_crossing(trace((0.6, 0.7)), 0.55) == (0, NEG)
    assert first_crossing(trace((0.5, 0.5), (0.5, 0.5), (0.3, 0.7)), 0.5, inclusive=True) == (
        2,
        NEG,
    )
    assert first_crossing(trace((0.95, 0.95)), 0.9) == (-1, NONE)


def test_first_crossings_equals_per_trace() -> None:
    rng = np.random.default_rng(0)
    traces = [rng.dirichlet([0.3, 0.3], size=n) for n in (0, 5, 1, 40, 0, 17, 3)]
    traces.append(np.full((6, 2), 0.5))  # never crosses
    offsets = np.concatenate([[0], np.cumsum([len(t) for t in traces])])
    step, code = first_crossings(np.concatenate(traces), offsets, 0.9)
    for j, t in enumerate(traces):
        assert (step[j], code[j]) == first_crossing(t, 0.9)


def test_first_crossings_rejects_bad_offsets() -> None:
    with pytest.raises(ValueError, match="offsets"):
        first_crossings(np.zeros((4, 2)), np.array([0, 3]), 0.9)
    with pytest.raises(ValueError, match=r"\(K, 2\)"):
        crossing_codes(np.zeros((4, 3)), 0.9)


probs = st.floats(0.0, 1.0) | st.just(float("nan"))


@given(st.lists(st.tuples(probs, probs), max_size=30), st.floats(0.05, 1.0), st.booleans())
@settings(max_examples=200, deadline=None)
def test_scalar_rule_equals_vectorised(rows, threshold: float, inclusive: bool) -> None:
    t = np.array(rows, dtype=np.float64).reshape(-1, 2)
    codes = crossing_codes(t, threshold, inclusive)
    assert [step_code(a, b, threshold, inclusive) for a, b in t] == codes.tolist()
    k, c = first_crossing(t, threshold, inclusive)
    decided = np.flatnonzero(codes)
    assert k == (decided[0] if decided.size else -1)
    assert c == (codes[decided[0]] if decided.size else NONE)


def test_rule_parameters_are_checked() -> None:
    with pytest.raises(DetectConfigError, match="threshold"):
        DecisionRule(threshold=1.5)
    with pytest.raises(DetectConfigError, match="start"):
        DecisionRule(start="later")
    with pytest.raises(DetectConfigError, match="start_offset_samples"):
        DecisionRule(start_offset_samples=-1)
    with pytest.raises(DetectConfigError, match=r"detect\.threshold"):
        DecisionRule.from_params({"inclusive": False, "start": "contact"})
    detect = {"threshold": 0.9, "inclusive": True, "window": 200, "start": "contact"}
    with pytest.raises(DetectConfigError, match=r"detect\.start_offset_samples"):
        DecisionRule.from_params(detect)  # every key from conf/detect, no default
    detect["start_offset_samples"] = 5
    rule = DecisionRule.from_params(detect, window=200)
    assert rule.window == 200 and rule.start_index(100) == 105 and rule.start_index(-1) == -1
    with pytest.raises(DetectConfigError, match=r"detect\.window = 200: must equal .* \(350\)"):
        DecisionRule.from_params(detect, window=350)  # not the network's window
    assert DecisionRule(start="first_sample", start_offset_samples=3).start_index(-1) == 3
