"""MiniRocket (aeon) as a strong non-deep baseline for window classification.

It is not a torch module and is not trained by SGD: `fit` transforms a (seeded,
strided) subset of the training windows with 10,000 random convolution kernels and fits
a ridge classifier; the transform of all half-million stride-1 windows would not fit in
memory, so `train.rocket_stride` thins them (documented in NOTES.md). The outputs follow
the same convention as the torch models: column 0 = P(success), 1 = P(failure).
"""

from __future__ import annotations

import numpy as np


class MiniRocketWindows:
    """aeon's MiniRocketClassifier on (N, C, window) float windows, labels 1 = failure."""

    def __init__(
        self,
        in_channels: int = 6,
        window: int = 350,
        n_kernels: int = 10000,
        max_dilations_per_kernel: int = 32,
        seed: int = 0,
    ) -> None:
        self.in_channels = in_channels
        self.window = window
        self.n_kernels = n_kernels
        self.max_dilations_per_kernel = max_dilations_per_kernel
        self.seed = seed
        self._clf = None

    def _check(self, x: np.ndarray) -> np.ndarray:
        if x.ndim != 3 or x.shape[1:] != (self.in_channels, self.window):
            raise ValueError(
                f"MiniRocketWindows: expected (N, {self.in_channels}, {self.window}), got {x.shape}"
            )
        return np.ascontiguousarray(x, dtype=np.float64)

    def fit(self, x: np.ndarray, y: np.ndarray) -> MiniRocketWindows:
        """Fit on windows `x` (N, C, window) and labels `y` (N,) in {0, 1}."""
        from aeon.classification.convolution_based import MiniRocketClassifier

        self._clf = MiniRocketClassifier(
            n_kernels=self.n_kernels,
            max_dilations_per_kernel=self.max_dilations_per_kernel,
            random_state=self.seed,
        )
        self._clf.fit(self._check(x), np.asarray(y).astype(int))
        return self

    def predict_proba(self, x: np.ndarray) -> np.ndarray:
        """(N, 2) scores [P(success), P(failure)]: sigmoid of the ridge decision value.

        aeon's ridge gives hard 0/1 "probabilities", which make ROC AUC a single point;
        the sigmoid of the decision value ranks windows (AUC) and thresholds at 0.5
        exactly as the ridge decides, but it is not calibrated (log-loss means little).
        """
        if self._clf is None:
            raise RuntimeError("MiniRocketWindows: call fit before predict_proba")
        x = self._check(x)
        classes = [int(c) for c in self._clf.classes_]
        if classes != [0, 1]:
            raise RuntimeError(f"MiniRocketWindows: fitted on classes {classes}, need [0, 1]")
        decision = np.asarray(self._clf.pipeline_.decision_function(x), dtype=np.float64)
        p_fail = 1.0 / (1.0 + np.exp(-decision))
        return np.stack([1.0 - p_fail, p_fail], axis=1)
