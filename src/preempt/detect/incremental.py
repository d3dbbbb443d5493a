"""Per-sample updates of a window classifier: what the online detector runs at 50 Hz.

Why: the robot gets one F/T sample every 20 ms and needs P(success), P(failure) of the
window ending at it. Re-running the network on the whole 350-sample window repeats
almost all of the previous step's work. For the dilated FCN only one new column of
each layer is new per sample, so `IncrementalFCN` keeps ring buffers of every layer's
recent outputs and computes just that column:

- conv layer l: a ring of its last (k_l - 1) d_l + 1 inputs; the new output column is
  one (f_l, k_l * c_l) matrix-vector product over the dilated taps;
- max-pool: a ring of the last `pool` conv outputs, max over it: the stride-1 pooled
  stream of `DilatedFCN.features`;
- dense: the window's flattened pool is the pooled stream at every `pool`-th position
  of the last conv_len - pool + 1 (a strided view of the ring, no gather); one
  (hidden, P f) matrix-vector product (Keras' time-major Flatten order, as
  `dense.weight` expects), then the (2, hidden) output layer and a softmax.

Rings are stored twice over (`_Ring`), so "the last R columns" is always one
contiguous slice, never a modulo gather. Arithmetic in float64, so the result equals
the float32 full-window forward pass to float32 rounding (tests: max |diff| <= 1e-5).

`FullWindowStepper` is the fallback for models without an incremental form (GRU,
transformer, MiniRocket): one full-window forward per sample.
"""

from __future__ import annotations

from typing import Any, Protocol

import numpy as np

from preempt.detect.scorer import Scorer, TorchScorer
from preempt.models.fcn import DilatedFCN


class Stepper(Protocol):
    """Fed one raw sample per call; probabilities once a full window has been seen."""

    window: int

    def reset(self) -> None: ...

    def push(self, sample: np.ndarray) -> np.ndarray | None:
        """(2,) [P(success), P(failure)] of the window ending at `sample`, or None."""
        ...


class _Ring:
    """The last `length` rows of a (·, width) stream, stored twice so they are one slice."""

    def __init__(self, length: int, width: int, dtype: Any = np.float64) -> None:
        self.length = length
        self.buf = np.zeros((2 * length, width), dtype=dtype)
        self.pos = 0  # where the next row goes; after a write, the oldest row

    def reset(self) -> None:
        self.buf[:] = 0
        self.pos = 0

    def write(self, row: np.ndarray) -> None:
        self.buf[self.pos] = row
        self.buf[self.pos + self.length] = row
        self.pos = (self.pos + 1) % self.length

    def latest(self) -> np.ndarray:
        """(length, width) view, oldest row first."""
        return self.buf[self.pos : self.pos + self.length]


class IncrementalFCN:
    """`preempt.models.fcn.DilatedFCN` (eval mode) one sample at a time."""

    def __init__(self, scorer: TorchScorer) -> None:
        model = scorer.model
        if not isinstance(model, DilatedFCN):
            raise TypeError(f"IncrementalFCN needs a DilatedFCN, got {type(model).__name__}")
        self.window = int(model.window)
        self.mean = scorer.mean.astype(np.float64)
        self.inv_std = 1.0 / scorer.std.astype(np.float64)
        self.layers: list[tuple[np.ndarray, np.ndarray, int, _Ring]] = []
        width = int(model.in_channels)
        for conv in model.convs:
            w = conv.weight.detach().double().numpy()  # (out, in, k)
            k, d = int(conv.kernel_size[0]), int(conv.dilation[0])
            flat = np.ascontiguousarray(w.transpose(0, 2, 1).reshape(w.shape[0], -1))
            bias = conv.bias.detach().double().numpy()
            self.layers.append((flat, bias, d, _Ring((k - 1) * d + 1, width)))
            width = w.shape[0]
        self.pool = int(model.pool)
        self.pooled_len = int(model.pooled_len)
        conv_len = self.window - int(model.span) + 1
        self.conv_ring = _Ring(self.pool, width)
        self.pooled_ring = _Ring(conv_len - self.pool + 1, width)
        self.taps = (self.pooled_len - 1) * self.pool + 1
        self.dense_w = model.dense.weight.detach().double().numpy()  # (hidden, P * f)
        self.dense_b = model.dense.bias.detach().double().numpy()
        self.out_w = model.out.weight.detach().double().numpy()
        self.out_b = model.out.bias.detach().double().numpy()
        self.count = 0

    def reset(self) -> None:
        for *_, ring in self.layers:
            ring.reset()
        self.conv_ring.reset()
        self.pooled_ring.reset()
        self.count = 0

    def logits(self, sample: np.ndarray) -> np.ndarray | None:
        """(2,) logits of the window ending at `sample`, or None before a full window."""
        v = (np.asarray(sample, dtype=np.float64) - self.mean) * self.inv_std
        for flat, bias, d, ring in self.layers:
            ring.write(v)
            v = flat @ ring.latest()[::d].ravel() + bias
            np.maximum(v, 0.0, out=v)
        self.conv_ring.write(v)
        self.pooled_ring.write(self.conv_ring.latest().max(axis=0))
        self.count += 1
        if self.count < self.window:
            return None
        pooled = self.pooled_ring.latest()[: self.taps : self.pool]  # (P, f), time-major
        h = self.dense_w @ pooled.ravel() + self.dense_b
        np.maximum(h, 0.0, out=h)
        return self.out_w @ h + self.out_b

    def push(self, sample: np.ndarray) -> np.ndarray | None:
        z = self.logits(sample)
        if z is None:
            return None
        e = np.exp(z - z.max())
        return e / e.sum()


class FullWindowStepper:
    """Any scorer: keep the last `window` raw samples, classify the whole window each push."""

    def __init__(self, scorer: Scorer) -> None:
        self.scorer = scorer
        self.window = int(scorer.window)
        self.ring = _Ring(self.window, int(scorer.in_channels), dtype=np.float32)
        self.count = 0

    def reset(self) -> None:
        self.ring.reset()
        self.count = 0

    def push(self, sample: np.ndarray) -> np.ndarray | None:
        self.ring.write(np.asarray(sample, dtype=np.float32))
        self.count += 1
        if self.count < self.window:
            return None
        return self.scorer.window_probs(self.ring.latest().T[None])[0]


def make_stepper(scorer: Scorer, incremental: bool = True) -> Stepper:
    """The incremental form when the model has one (the dilated FCN), else the fallback."""
    if incremental and isinstance(scorer, TorchScorer) and isinstance(scorer.model, DilatedFCN):
        return IncrementalFCN(scorer)
    return FullWindowStepper(scorer)
