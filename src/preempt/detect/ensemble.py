"""The fold ensemble of a cross-fit: the mean probability of its K fold models.

What a cross-fit deploys on attempts no fold saw (the verification set): each fold
model is one exported detector (`preempt.detect.scorer.load_scorer`), the ensemble
averages their [P(success), P(failure)] window by window.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from preempt.data.folds import FOLD_DIR
from preempt.detect.scorer import load_scorer


@dataclass(eq=False)
class EnsembleScorer:
    """The mean [P(success), P(failure)] of its members (same window, channels and
    decision period, so the mean is held where each member's output is)."""

    members: list[Any]

    def __post_init__(self) -> None:
        if not self.members:
            raise ValueError("an ensemble needs at least one member")
        first = self.members[0]
        self.window, self.in_channels = int(first.window), int(first.in_channels)
        self.decision_period = int(getattr(first, "decision_period", 1))
        for m in self.members:
            same = (int(m.window), int(m.in_channels), int(getattr(m, "decision_period", 1)))
            if same != (self.window, self.in_channels, self.decision_period):
                raise ValueError("ensemble members differ in window, channels or period")

    def stream_probs(self, ft: np.ndarray) -> np.ndarray:
        return np.mean([m.stream_probs(ft) for m in self.members], axis=0)

    def window_probs(self, windows: np.ndarray) -> np.ndarray:
        return np.mean([m.window_probs(windows) for m in self.members], axis=0)


def fold_scorers(models_dir: str | Path, k: int) -> list[Any]:
    """The K fold models of a cross-fit's export folder (`fold_0` .. `fold_{k-1}`)."""
    root = Path(models_dir)
    return [load_scorer(root / FOLD_DIR.format(f)) for f in range(k)]


def load_ensemble(models_dir: str | Path, k: int) -> EnsembleScorer:
    """The fold ensemble from a cross-fit's export folder."""
    return EnsembleScorer(fold_scorers(models_dir, k))
