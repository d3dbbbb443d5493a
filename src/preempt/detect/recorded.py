"""The authors' own detector, reconstructed from what it recorded.

Twist-Preemptive-Verification logs the robot's live detector output in its 9th column,
"[p_success, p_failure]" ("(-50.0, -50.0)" before it started); the store keeps it as
`detector` (N, 2), NaN where absent. Applying the same rule (`preempt.detect.rule`) to
that trace recovers what the robot decided: which attempts it preempted (Neg), when,
and with what confidence. Under the preemptive policy a Neg stops the attempt, so the
file should end at (or a few ticks after) the Neg: `samples_after_decision` checks it.
Labels of preempted attempts are 0 (failure) by construction, so TN and FN cannot be
told apart in this experiment (the paper says as much); we report the label x decision
cross-table and the detector's own statistics (MTN, preempted and non-classified
fractions), not a confusion matrix.

`agreement` compares our detector, run on the same F/T streams, with those decisions.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pandas as pd

from preempt.data.store import Store
from preempt.detect.confusion import durations, sample_times
from preempt.detect.rule import NEG, NONE, POS, DecisionRule, decision_names, first_crossings


def _mean(x: np.ndarray) -> float | None:
    x = np.asarray(x, dtype=np.float64)
    return float(np.mean(x)) if x.size else None


def reconstruct(
    store: Store,
    attempt_ids: np.ndarray,
    rule: DecisionRule,
    time_source: str = "samples",
    sample_period_s: float = 0.02,
) -> pd.DataFrame:
    """Per attempt: the recorded detector's first output, decision, its time and confidence."""
    ids = np.asarray(attempt_ids, dtype=np.int64)
    lo, hi = store.offsets[ids], store.offsets[ids + 1]
    # the attempts' rows, concatenated: one arange per attempt (a loop over attempts)
    parts = [np.arange(a, b) for a, b in zip(lo, hi, strict=True)]
    rows = np.concatenate(parts) if parts else np.zeros(0, dtype=np.int64)
    probs = store.detector[rows].astype(np.float64)
    offsets = np.concatenate([[0], np.cumsum(hi - lo)])
    step, code = first_crossings(probs, offsets, rule.threshold, rule.inclusive)
    live = ~np.isnan(probs[:, 0])
    cum = np.concatenate([[0], np.cumsum(live)])
    n_live = cum[offsets[1:]] - cum[offsets[:-1]]
    live_idx = np.flatnonzero(live)
    seg = np.searchsorted(offsets, live_idx, side="right") - 1
    first_live = np.full(ids.size, -1, dtype=np.int64)
    segs, first = np.unique(seg, return_index=True)
    first_live[segs] = live_idx[first] - offsets[segs]
    decided = step >= 0
    at = np.full((ids.size, 2), np.nan)
    at[decided] = probs[offsets[:-1][decided] + step[decided]]
    confidence = np.where(code == POS, at[:, 0], np.where(code == NEG, at[:, 1], np.nan))
    n = store.attempts["n_samples"].to_numpy()[ids]
    return pd.DataFrame(
        {
            "attempt_id": ids,
            "success": store.attempts["success"].to_numpy(dtype=bool)[ids],
            "n_samples": n,
            "duration_s": durations(store, ids, time_source, sample_period_s),
            "first_output_index": first_live,
            "n_outputs": n_live.astype(np.int64),
            "decision": decision_names(code),
            "code": code.astype(np.int64),
            "decision_index": step,
            "decision_time_s": sample_times(store, ids, step, time_source, sample_period_s),
            "confidence": confidence,
            "samples_after_decision": np.where(decided, n - 1 - step, -1),
        }
    )


def summary(frame: pd.DataFrame) -> dict[str, Any]:
    """The recorded detector's statistics over the attempts of `frame` (`reconstruct`)."""
    n = len(frame)
    code = frame["code"].to_numpy()
    neg, pos, none = code == NEG, code == POS, code == NONE
    live = frame["n_outputs"].to_numpy() > 0
    t = frame["decision_time_s"].to_numpy()
    lag = (frame["decision_index"] - frame["first_output_index"]).to_numpy()
    success = frame["success"].to_numpy(dtype=bool)
    after = frame["samples_after_decision"].to_numpy()
    table = {
        f"{'success' if s else 'failure'}_{name}": int(np.count_nonzero((success == s) & mask))
        for s in (True, False)
        for name, mask in (("pos", pos), ("neg", neg), ("none", none))
    }
    return {
        "attempts": n,
        "with_output": int(live.sum()),
        "preempted": int(neg.sum()),
        "preempted_fraction": float(neg.mean()) if n else None,
        "pos": int(pos.sum()),
        "pos_fraction": float(pos.mean()) if n else None,
        "non_classified": int(none.sum()),
        "non_classified_fraction": float(none.mean()) if n else None,
        "mtn_s": _mean(t[neg]),
        "mtp_s": _mean(t[pos]),
        "mean_confidence_neg": _mean(frame["confidence"].to_numpy()[neg]),
        "mean_confidence_pos": _mean(frame["confidence"].to_numpy()[pos]),
        "median_samples_first_output_to_decision": (
            float(np.median(lag[~none])) if (~none).any() else None
        ),
        "max_samples_after_neg": int(after[neg].max()) if neg.any() else None,
        "label_x_decision": table,
    }


def aligned_starts(recorded: pd.DataFrame, window: int) -> np.ndarray:
    """First-window starts at which our detector's first output falls on the robot's."""
    first = recorded["first_output_index"].to_numpy()
    return np.where(first >= window - 1, first - window + 1, -1).astype(np.int64)


def agreement(ours: pd.DataFrame, theirs: pd.DataFrame) -> dict[str, Any]:
    """How often our decision (Pos / Neg / none) equals the recorded one, and how far
    apart the decision times are where both decided the same (ours minus theirs, s)."""
    m = ours[["attempt_id", "code", "decision_time_s"]].merge(
        theirs[["attempt_id", "code", "decision_time_s"]], on="attempt_id", suffixes=("", "_rec")
    )
    if len(m) != len(ours) or len(m) != len(theirs):
        raise ValueError("agreement needs the same attempts in both tables")
    same = m["code"].to_numpy() == m["code_rec"].to_numpy()
    both = same & (m["code"].to_numpy() != NONE)
    dt = (m["decision_time_s"] - m["decision_time_s_rec"]).to_numpy()[both]
    crosstab = {
        f"ours_{a}_theirs_{b}": int(
            np.count_nonzero((m["code"] == ca).to_numpy() & (m["code_rec"] == cb).to_numpy())
        )
        for a, ca in (("pos", POS), ("neg", NEG), ("none", NONE))
        for b, cb in (("pos", POS), ("neg", NEG), ("none", NONE))
    }
    return {
        "attempts": len(m),
        "agree": int(same.sum()),
        "agreement_pct": 100.0 * float(same.mean()) if len(m) else None,
        "both_decided_same": int(both.sum()),
        "time_diff_mean_s": _mean(dt),
        "time_diff_median_s": float(np.median(dt)) if dt.size else None,
        "time_diff_abs_mean_s": _mean(np.abs(dt)),
        "crosstab": crosstab,
    }
