"""Scoring with memory bounded by construction, and refusing outputs that are not finite.

`preempt.detect.scorer` scores a whole attempt at once: a network's `forward_stream`
evaluates up to 4096 windows per call, so the memory of one call grows with the model
(a registry-valid GRU of hidden 1000 and 2 layers keeps 4096 x 350 x 1000 floats per
layer). `BoundedScorer` wraps any scorer and hands it at most as many windows per call
as `budget_bytes` allows, from an upper estimate of one window's activations
(`bytes_per_window`: the window's samples times the widths of the network's layers).
Where one call over the whole attempt fits the budget the inner scorer is called as
before, so its numbers are unchanged; otherwise the stream is cut into pieces of whole
windows (overlapping by `window - 1` samples, starting on the model's decision period)
whose outputs are those of the windows they hold.

Every output is checked: a model with NaN or infinite weights gives probabilities that
are not finite, which `ScoringError` refuses instead of counting every attempt as
"never classified".

Example:
  scorer = BoundedScorer(load_scorer("models/train/model.pt"))
  probs = scorer.stream_probs(ft)
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import torch

from preempt.errors import UserError

#: the memory one scoring call may take for activations (bytes)
SCORING_BUDGET_BYTES = 1 << 30
#: bytes of one activation (float32)
_FLOAT = 4
#: activations per hidden unit and step, by recurrent cell: gates and output, twice (torch's
#: CPU kernels keep the input projections and each layer's output alongside)
_RNN_FACTOR = {"GRU": 8, "LSTM": 10, "RNN_TANH": 4, "RNN_RELU": 4}


class ScoringError(UserError, ValueError):
    """A model whose outputs cannot be used (not finite); the caller names the file."""


def _inner_model(scorer: Any) -> Any:
    """The torch network under `scorer` and its wrappers (None for MiniRocket)."""
    while scorer is not None and not hasattr(scorer, "model"):
        scorer = getattr(scorer, "inner", None)
    model = getattr(scorer, "model", None)
    return model if isinstance(model, torch.nn.Module) else None


def _width(module: torch.nn.Module, window: int) -> int:
    """Floats one module's output (and workspace) holds per sample of a window."""
    if isinstance(module, torch.nn.RNNBase):
        dirs = 2 if module.bidirectional else 1
        factor = _RNN_FACTOR.get(module.mode, 10)
        return factor * module.hidden_size * dirs * module.num_layers
    if isinstance(module, torch.nn.Conv1d):
        return module.out_channels
    if isinstance(module, torch.nn.Linear):
        return module.out_features
    if isinstance(module, torch.nn.MultiheadAttention):
        return 3 * module.embed_dim + module.num_heads * window
    return 0


def bytes_per_window(scorer: Any) -> int:
    """An upper estimate of the activation bytes one window costs the scorer."""
    window, channels = int(scorer.window), int(scorer.in_channels)
    model = _inner_model(scorer)
    widths = channels + (sum(_width(m, window) for m in model.modules()) if model else 0)
    return _FLOAT * window * max(widths, 1)


@dataclass(eq=False)
class BoundedScorer:
    """`inner` (a `Scorer`), called with at most `budget_bytes` of windows at a time."""

    inner: Any
    budget_bytes: int = SCORING_BUDGET_BYTES

    def __post_init__(self) -> None:
        self.window = int(self.inner.window)
        self.in_channels = int(self.inner.in_channels)
        self.period = int(getattr(self.inner, "decision_period", 1))
        self.per_call = max(1, self.budget_bytes // bytes_per_window(self.inner))

    def __getattr__(self, name: str) -> Any:
        if name == "inner":  # not set yet (copying): no recursion
            raise AttributeError(name)
        return getattr(self.inner, name)  # e.g. decision_period, config_period

    def stream_probs(self, ft: np.ndarray) -> np.ndarray:
        ft = np.asarray(ft)
        n = ft.shape[0] - self.window + 1 if ft.ndim == 2 else 0
        piece = self.period * self.per_call  # windows per call; 1 in `period` is scored
        if n <= piece:
            return _finite(self.inner.stream_probs(ft))
        parts = [
            _finite(self.inner.stream_probs(ft[lo : lo + piece + self.window - 1]))
            for lo in range(0, n, piece)
        ]
        return np.concatenate(parts)

    def window_probs(self, windows: np.ndarray) -> np.ndarray:
        windows = np.asarray(windows)
        if windows.shape[0] <= self.per_call:
            return _finite(self.inner.window_probs(windows))
        parts = [
            _finite(self.inner.window_probs(windows[lo : lo + self.per_call]))
            for lo in range(0, windows.shape[0], self.per_call)
        ]
        return np.concatenate(parts)


def _finite(probs: np.ndarray) -> np.ndarray:
    if not np.isfinite(probs).all():
        raise ScoringError(
            "the model's probabilities are not finite (NaN or infinite weights?); retrain or "
            "re-export it"
        )
    return probs
