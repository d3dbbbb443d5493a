"""Contact detection on synthetic traces with known contact."""

from __future__ import annotations

import numpy as np
import pytest

from preempt.data.contact import ContactRule, detect_contact
from preempt.data.synthetic import SyntheticDataset
from preempt.data.validate import parse_file


def trace(n: int = 1200, contact: int = 400, step: float = -6.0, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    held = np.repeat(rng.normal(0, 0.5, n), 3)[:n]  # sensor values held for 3 rows
    fz = held + np.linspace(0, 2.5, n)  # a slow drift of 2.5 N, below any step
    fz[contact:] += step
    return fz


@pytest.mark.parametrize("seed", range(5))
@pytest.mark.parametrize("contact", [200, 377, 900])
def test_finds_the_step_at_contact(seed: int, contact: int) -> None:
    assert detect_contact(trace(contact=contact, seed=seed)) == contact


def test_upward_spike_counts_too() -> None:
    assert detect_contact(trace(step=+8.0)) == 400


def test_slow_drift_alone_is_not_contact() -> None:
    fz = trace(step=0.0) + np.linspace(0, 10, 1200)  # 12.5 N over 24 s, but never a jump
    assert detect_contact(fz) == -1


def test_transient_before_min_index_is_ignored() -> None:
    fz = trace()
    fz[40:45] -= 12.0  # start-of-motion transient
    assert detect_contact(fz) == 400
    assert detect_contact(fz, ContactRule(min_index=0)) == 40


def test_threshold_and_window_are_parameters() -> None:
    fz = trace(step=-2.0)
    assert detect_contact(fz) == -1  # a 2 N step is under the default 3 N
    assert detect_contact(fz, ContactRule(threshold_n=1.8, baseline_samples=50)) in range(400, 404)
    with pytest.raises(ValueError, match="baseline_samples"):
        detect_contact(fz, ContactRule(baseline_samples=0))


def test_short_trace_without_contact() -> None:
    assert detect_contact(np.zeros(100)) == -1
    assert detect_contact(np.zeros(0)) == -1


def test_synthetic_dataset_contacts(synthetic: SyntheticDataset) -> None:
    for attempts in synthetic.attempts.values():
        for rel, _, contact, _ in attempts:
            parsed, _ = parse_file(synthetic.tree / rel)
            assert parsed is not None
            assert abs(detect_contact(parsed.ft[:, 2]) - contact) <= 1, rel
