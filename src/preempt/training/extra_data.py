"""Extra training data: the preemptive experiment's attempts that ran to their end.

Issue 17 asks whether more signal helps: the preemptive verification experiment has 330
attempts, and those its recorded detector (the authors') did not preempt ran to their
natural end with a true outcome, like a training attempt. They are added to every fold's
training set of a cross-fit (`preempt.data.folds.FoldPlan.extra_ids`), never to its
out-of-fold set, so the out-of-fold traces stay those of the training experiment's
attempts and the cross-fit with and without them can be compared paired on the same
attempts.

Selection bias, stated: the kept attempts are those the authors' detector let run. Its
true negatives (caught failures, preempted) are missing, so the extra failures are the
ones that looked like successes to it, and the extra set holds more successes than the
training experiment. What a model learns from them is skewed towards hard failures.
The verification attempts (params `detect.experiment`) are not touched.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from preempt.data.store import Store
from preempt.training.data import attempt_set

#: the recorded detector's decision that preempted an attempt (the Store's column value)
PREEMPTED = "failure"


def completed_ids(store: Store, experiment: str, window: int) -> np.ndarray:
    """Ascending ids of `experiment`'s attempts that its recorded detector did not preempt
    and that have a full window after contact (as training takes attempts)."""
    with_window = attempt_set(store, experiment, window).attempt_ids
    decision = store.attempts.loc[with_window, "detector_decision"].astype(str)
    return np.sort(np.asarray(with_window, dtype=np.int64)[(decision != PREEMPTED).to_numpy()])


def as_training(store: Store, ids: np.ndarray, experiment: str) -> Store:
    """`store` in which the attempts `ids` belong to `experiment` (the training one), so a
    fit sees them; arrays shared, not copied."""
    attempts = store.attempts.copy()
    attempts.loc[np.asarray(ids, dtype=np.int64), "experiment"] = experiment
    return dataclasses.replace(store, attempts=attempts)
