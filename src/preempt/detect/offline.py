"""The offline detector: whole attempts at once, for evaluation.

Per attempt, one `forward_stream` pass gives the probabilities of every window from the
rule's start to the attempt's end (what the online detector would output at each of
those samples); the rule then finds every attempt's first crossing in one vectorised
call over the concatenated traces (`preempt.detect.rule.first_crossings`). Its decisions
and times equal the online detector's (tests), at a fraction of the cost.

Window k of an attempt whose first window starts at sample s ends at sample
s + window - 1 + k: the decision index is that end sample.
"""

from __future__ import annotations

import logging

import numpy as np
import pandas as pd
from tqdm import tqdm

from preempt.data.store import Store
from preempt.detect.confusion import durations, sample_times
from preempt.detect.rule import DecisionRule, decision_names, first_crossings
from preempt.detect.scorer import Scorer

log = logging.getLogger(__name__)

#: columns of a decisions table (one row per attempt)
DECISION_COLUMNS = (
    "attempt_id",
    "experiment",
    "file",
    "success",
    "n_samples",
    "duration_s",
    "contact_index",
    "start_index",
    "n_windows",
    "decision",
    "code",
    "decision_index",
    "decision_time_s",
    "p_success",
    "p_failure",
)


def start_indices(store: Store, attempt_ids: np.ndarray, rule: DecisionRule) -> np.ndarray:
    """First sample of each attempt's first window under `rule` (-1: no contact)."""
    contact = store.attempts["contact_index"].to_numpy()[np.asarray(attempt_ids, dtype=np.int64)]
    if rule.start == "first_sample":
        return np.full(contact.shape, rule.start_offset_samples, dtype=np.int64)
    return np.where(contact >= 0, contact + rule.start_offset_samples, -1).astype(np.int64)


def stream_traces(
    store: Store,
    attempt_ids: np.ndarray,
    scorer: Scorer,
    starts: np.ndarray,
    progress: bool = False,
) -> tuple[np.ndarray, np.ndarray]:
    """Concatenated probability traces (M, 2) and their offsets (len(ids) + 1,).

    Attempt j's trace has one row per window from `starts[j]`; it is empty when the
    attempt has no contact (start -1) or fewer samples than a window after the start.
    """
    ids = np.asarray(attempt_ids, dtype=np.int64)
    traces: list[np.ndarray] = []
    lengths = np.zeros(ids.size, dtype=np.int64)
    for j, (aid, start) in enumerate(
        tqdm(zip(ids, starts, strict=True), total=ids.size, desc="detect", disable=not progress)
    ):
        ft = store.ft[store.rows(int(aid))]
        if start < 0 or ft.shape[0] - start < scorer.window:
            continue
        probs = scorer.stream_probs(ft[start:])
        traces.append(probs)
        lengths[j] = probs.shape[0]
    offsets = np.concatenate([[0], np.cumsum(lengths)])
    probs = np.concatenate(traces) if traces else np.empty((0, 2))
    return probs, offsets


def decide(
    store: Store,
    attempt_ids: np.ndarray,
    scorer: Scorer,
    rule: DecisionRule,
    time_source: str = "samples",
    sample_period_s: float = 0.02,
    starts: np.ndarray | None = None,
    progress: bool = False,
) -> pd.DataFrame:
    """The decisions table (`DECISION_COLUMNS`) of `attempt_ids` under `rule`.

    `starts` overrides the rule's first-window start per attempt (e.g. aligned to where
    the authors' robot began classifying).
    """
    if scorer.window != rule.window:
        raise ValueError(f"model window {scorer.window} != detect window {rule.window}")
    ids = np.asarray(attempt_ids, dtype=np.int64)
    starts = start_indices(store, ids, rule) if starts is None else np.asarray(starts, np.int64)
    no_contact = ids[starts < 0]
    if no_contact.size:
        log.warning("no contact, so no windows (non-classified), for attempts %s", no_contact)
    probs, offsets = stream_traces(store, ids, scorer, starts, progress)
    step, code = first_crossings(probs, offsets, rule.threshold, rule.inclusive)
    decided = step >= 0
    index = np.where(decided, starts + rule.window - 1 + step, -1)
    at = np.full((ids.size, 2), np.nan)
    at[decided] = probs[offsets[:-1][decided] + step[decided]]
    info = store.attempts.loc[ids]
    return pd.DataFrame(
        {
            "attempt_id": ids,
            "experiment": info["experiment"].to_numpy(),
            "file": info["file"].to_numpy(),
            "success": info["success"].to_numpy(dtype=bool),
            "n_samples": info["n_samples"].to_numpy(),
            "duration_s": durations(store, ids, time_source, sample_period_s),
            "contact_index": info["contact_index"].to_numpy(),
            "start_index": starts,
            "n_windows": np.diff(offsets),
            "decision": decision_names(code),
            "code": code.astype(np.int64),
            "decision_index": index,
            "decision_time_s": sample_times(store, ids, index, time_source, sample_period_s),
            "p_success": at[:, 0],
            "p_failure": at[:, 1],
        }
    )
