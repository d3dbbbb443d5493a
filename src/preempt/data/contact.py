"""First contact between bearing and bracket: "the first Fz spike after the approach".

What the real traces show: while the hand moves down, Fz hovers near 0 N with noise of
about ±1 N (values held for 1-9 rows, because the sensor updates slower than the log),
slow drifts of 1-3 N, and motion transients in the first ~2 s. At contact Fz steps down
by several newtons within one sensor update (-4 to -20 N). A threshold against a baseline
taken once from the first samples fails on the drifts; so the rule compares each sample
with the median of the `baseline_samples` samples just before it:

    contact = first i >= min_index with |Fz[i] - median(Fz[i-W:i])| > threshold_n

The preemptive files check the rule without looking at outcomes: the robot's own detector
started a fixed time after its contact event, and with the defaults (W = 25, 3 N, from
sample 150) the first live detector output follows the detected contact by 457 samples
(median) in 93 % of those files within ±5 samples (the alternatives compared:
docs/decisions/0013-contact-rule.md).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view

#: samples searched per step; contact is usually within the first 500 after min_index
_CHUNK = 512


@dataclass(frozen=True)
class ContactRule:
    """Parameters of the contact rule (conf/data: `contact`)."""

    baseline_samples: int = 25
    threshold_n: float = 3.0
    min_index: int = 150

    @classmethod
    def from_params(cls, data: dict[str, Any]) -> ContactRule:
        c = data["contact"]
        return cls(
            baseline_samples=int(c["baseline_samples"]),
            threshold_n=float(c["threshold_n"]),
            min_index=int(c["min_index"]),
        )


def detect_contact(fz: np.ndarray, rule: ContactRule = ContactRule()) -> int:
    """Sample index of first contact in one attempt's Fz trace, or -1 if none is found.

    Vectorised per chunk (a sliding-window median), so the cost is proportional to how far
    into the attempt the contact lies, not to the attempt's length.
    """
    fz = np.asarray(fz, dtype=np.float64)
    w = rule.baseline_samples
    if w < 1:
        raise ValueError("contact.baseline_samples must be >= 1")
    start = max(rule.min_index, w)
    while start < fz.shape[0]:
        stop = min(start + _CHUNK, fz.shape[0])
        # baseline for sample i is median(fz[i-w:i]); windows begin at start-w .. stop-1-w
        windows = sliding_window_view(fz[start - w : stop - 1], w)
        baseline = np.median(windows, axis=1)
        hits = np.flatnonzero(np.abs(fz[start:stop] - baseline) > rule.threshold_n)
        if hits.size:
            return int(start + hits[0])
        start = stop
    return -1
