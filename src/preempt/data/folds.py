"""The cross-fit's fold plan: which training attempts, which fold, and its file.

Fitting writes the plan beside the fold models (`plan.json` in the stage's export
folder), evaluation reads it back to score each fold's held-out attempts with the one
model that never saw them (decision 0040). Both sides deal with the plan, so it lives
below both; the folds themselves are `preempt.data.index.cv_folds`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from preempt import io
from preempt.readers import InputFileError, load_json_object

#: the plan's file in a cross-fit's export folder, and its format tag
PLAN_FILE, FORMAT = "plan.json", "preempt-crossfit-plan/1"
#: an export folder per fold model, and the refit's
FOLD_DIR, REFIT_DIR = "fold_{}", "refit"


@dataclass(frozen=True)
class FoldPlan:
    """The cross-fit's attempts (ascending store ids), each one's fold, and the attempts
    every fold also trains on (`extra_ids`: never held out, so the out-of-fold traces are
    those of `attempt_ids` alone)."""

    attempt_ids: np.ndarray
    fold: np.ndarray
    k: int
    seed: int
    extra_ids: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))

    def train_ids(self, f: int) -> np.ndarray:
        """The attempts fold `f`'s model learns from (every fold but `f`, and the extra)."""
        return np.concatenate([self.attempt_ids[self.fold != f], self.extra_ids])

    def held_ids(self, f: int) -> np.ndarray:
        return self.attempt_ids[self.fold == f]

    def same_folds(self, other: FoldPlan) -> bool:
        """Whether `other` deals the same attempts into the same folds."""
        return (
            self.k == other.k
            and np.array_equal(self.attempt_ids, other.attempt_ids)
            and np.array_equal(self.fold, other.fold)
        )


def save(folder: Path, plan: FoldPlan, fits: dict[str, Any]) -> None:
    """Write the plan and what the fitting knows (`fits`: per-fold summaries, the refit's,
    the pretraining's) as `folder/plan.json`; no seconds, so the file is reproducible."""
    record = {
        "format": FORMAT,
        "k": plan.k,
        "seed": plan.seed,
        "attempt_ids": [int(i) for i in plan.attempt_ids],
        "fold": [int(f) for f in plan.fold],
        "extra_ids": [int(i) for i in plan.extra_ids],
        **fits,
    }
    io.write_json(folder / PLAN_FILE, io.json_safe(record))


def load(folder: str | Path) -> tuple[FoldPlan, dict[str, Any]]:
    """(plan, the rest of the record) of a cross-fit's export folder; ValueError naming
    the file and the stage that writes it if it is not one."""
    path = Path(folder) / PLAN_FILE
    try:
        record = load_json_object(path, "a cross-fit's plan")
        if record.get("format") != FORMAT:
            raise InputFileError(f"{path}: format {record.get('format')!r}, expected {FORMAT}")
        arrays = {k: np.asarray(record.pop(k), dtype=np.int64) for k in ("attempt_ids", "fold")}
        extra = np.asarray(record.pop("extra_ids"), dtype=np.int64)
        k, seed = int(record.pop("k")), int(record.pop("seed"))
    except (InputFileError, KeyError, TypeError, ValueError) as err:
        raise ValueError(f"{err}; the cross-fit stage that exports {folder} writes it") from err
    if arrays["fold"].shape != arrays["attempt_ids"].shape or (arrays["fold"] >= k).any():
        raise ValueError(f"{path}: one fold in 0..{k - 1} per attempt expected")
    record.pop("format")
    return FoldPlan(arrays["attempt_ids"], arrays["fold"], k, seed, extra), record
