"""Reconstruction of the authors' recorded detector, and agreement with ours."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from builders import confident_scorer

from preempt.data.store import Store
from preempt.data.synthetic import DETECTOR_LAG
from preempt.detect.offline import decide
from preempt.detect.recorded import agreement, aligned_starts, reconstruct, summary
from preempt.detect.rule import NEG, NONE, POS, DecisionRule


def store_from(detectors: list[np.ndarray], success: list[bool]) -> Store:
    """A minimal valid store whose attempts carry the given recorded detector traces."""
    n = [len(d) for d in detectors]
    offsets = np.concatenate([[0], np.cumsum(n)])
    attempts = pd.DataFrame(
        {
            "experiment": "preemptive",
            "file": [f"x/{k}.csv" for k in range(len(n))],
            "start_time": pd.Timestamp("2022-09-13", tz="UTC"),
            "n_samples": n,
            "duration_s": [(k - 1) * 0.02 for k in n],
            "success": success,
            "contact_index": 10,
            "contact_time_s": 0.2,
        }
    )
    total = int(offsets[-1])
    t = np.concatenate([np.arange(k) * 0.02 for k in n])
    return Store(
        attempts=attempts,
        ft=np.zeros((total, 6), np.float32),
        t=t,
        detector=np.concatenate(detectors).astype(np.float32),
        offsets=offsets,
    )


def recorded(n: int, first: int, values: list[tuple[float, float]]) -> np.ndarray:
    d = np.full((n, 2), np.nan)
    d[first : first + len(values)] = values
    return d


def test_reconstruction_of_hand_made_traces() -> None:
    traces = [
        recorded(50, 20, [(0.5, 0.5), (0.2, 0.8), (0.05, 0.95)] + [(0.4, 0.6)] * 27),  # Neg @22
        recorded(40, 30, [(0.92, 0.08)] * 10),  # Pos at the first output
        recorded(30, 10, [(0.6, 0.4)] * 20),  # never decides
        np.full((25, 2), np.nan),  # never started
        recorded(60, 20, [(0.3, 0.7)] * 5 + [(0.06, 0.94)] + [(0.5, 0.5)] * 34),  # Neg @25
    ]
    store = store_from(traces, [False, True, True, False, True])
    rec = reconstruct(store, np.arange(5), DecisionRule(), "samples", 0.02)
    assert rec["code"].tolist() == [NEG, POS, NONE, NONE, NEG]
    assert rec["decision_index"].tolist() == [22, 30, -1, -1, 25]
    assert rec["first_output_index"].tolist() == [20, 30, 10, -1, 20]
    assert rec["n_outputs"].tolist() == [30, 10, 20, 0, 40]
    np.testing.assert_allclose(rec["decision_time_s"].to_numpy()[[0, 1, 4]], [0.46, 0.62, 0.52])
    np.testing.assert_allclose(rec["confidence"].to_numpy()[[0, 1, 4]], [0.95, 0.92, 0.94])
    assert rec["samples_after_decision"].tolist() == [27, 9, -1, -1, 34]
    s = summary(rec)
    assert s["preempted"] == 2 and s["preempted_fraction"] == pytest.approx(0.4)
    assert s["non_classified"] == 2 and s["pos"] == 1 and s["with_output"] == 4
    assert s["mtn_s"] == pytest.approx((0.46 + 0.52) / 2)
    assert s["label_x_decision"]["success_neg"] == 1 and s["label_x_decision"]["failure_none"] == 1
    assert s["median_samples_first_output_to_decision"] == pytest.approx(2.0)
    assert aligned_starts(rec, 21).tolist() == [0, 10, -1, -1, 0]


def test_reconstruction_of_synthetic_preemptive_files(synthetic_store: Store) -> None:
    s = synthetic_store
    ids = s.ids("preemptive")
    rec = reconstruct(s, ids, DecisionRule(), "timestamps", 0.02)
    contact = s.attempts.loc[ids, "contact_index"].to_numpy()
    # the generator starts the live output DETECTOR_LAG samples after contact, confident
    # (P of the true class in [0.91, 0.99]), so the robot decided at its first output
    np.testing.assert_array_equal(rec["first_output_index"], contact + DETECTOR_LAG)
    np.testing.assert_array_equal(rec["decision_index"], rec["first_output_index"])
    expected = np.where(s.attempts.loc[ids, "success"].to_numpy(), POS, NEG)
    np.testing.assert_array_equal(rec["code"], expected)
    assert (rec["confidence"] > 0.9).all()
    first = s.offsets[ids] + rec["decision_index"].to_numpy()
    np.testing.assert_allclose(rec["decision_time_s"], s.t[first])
    # the preprocessing summary of the same column agrees
    np.testing.assert_array_equal(
        rec["decision_index"], s.attempts.loc[ids, "detector_decision_index"]
    )
    # reactive files have no live output: nothing to reconstruct
    assert (reconstruct(s, s.ids("reactive"), DecisionRule())["n_outputs"] == 0).all()


def test_agreement_with_our_detector(synthetic_store: Store, paper_net: dict) -> None:
    s = synthetic_store
    ids = s.ids("preemptive")
    rule = DecisionRule(threshold=0.6)
    rec = reconstruct(s, ids, rule)
    ours = decide(s, ids, confident_scorer(paper_net, 4), rule, starts=aligned_starts(rec, 350))
    assert (ours["start_index"] + 349 == rec["first_output_index"]).all()
    a = agreement(ours, rec)
    same = ours["code"].to_numpy() == rec["code"].to_numpy()
    assert a["attempts"] == len(ids) and a["agree"] == int(same.sum())
    assert a["agreement_pct"] == pytest.approx(100.0 * same.mean())
    assert sum(a["crosstab"].values()) == len(ids)
    assert a["agree"] == sum(a["crosstab"][f"ours_{k}_theirs_{k}"] for k in ("pos", "neg", "none"))
    # a table against itself agrees fully, at zero time difference
    self_a = agreement(rec, rec)
    assert self_a["agreement_pct"] == 100.0 and self_a["time_diff_abs_mean_s"] == 0.0
    with pytest.raises(ValueError, match="same attempts"):
        agreement(ours.iloc[:2], rec)
