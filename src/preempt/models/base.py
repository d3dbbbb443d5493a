"""The interface every window classifier shares, so training never needs to know the model.

A model classifies a window of `window` samples of the 6-channel F/T stream into two
classes, index 0 = success and 1 = failure (the order of the recorded detector output,
P(success), P(failure)). Training feeds it *streams*: `window_logits(x, starts)` gets a
concatenation of whole attempts `x` (B, 6, T) and the start indices of the windows wanted,
so a model that can share work between overlapping windows (the dilated FCN) does, and
the others simply cut the windows out.
"""

from __future__ import annotations

import torch
from torch import nn

#: Class indices of the two outputs (the order of the recorded detector columns).
SUCCESS, FAILURE = 0, 1


class WindowClassifier(nn.Module):
    """Base class: `forward((N, C, window)) -> (N, 2)` logits, plus stream helpers."""

    window: int
    in_channels: int

    def __init__(self, in_channels: int, window: int) -> None:
        super().__init__()
        if window < 1 or in_channels < 1:
            raise ValueError(f"window ({window}) and in_channels ({in_channels}) must be >= 1")
        self.in_channels = in_channels
        self.window = window

    def check_windows(self, x: torch.Tensor) -> None:
        """Raise a clear error when `x` is not (N, in_channels, window)."""
        if torch.jit.is_tracing():  # ONNX export: the shape is fixed by the example input
            return
        if x.ndim != 3 or x.shape[1] != self.in_channels or x.shape[2] != self.window:
            raise ValueError(
                f"{type(self).__name__}: expected windows of shape (N, {self.in_channels}, "
                f"{self.window}), got {tuple(x.shape)}"
            )

    def window_logits(self, x: torch.Tensor, starts: torch.Tensor) -> torch.Tensor:
        """Logits (N, 2) of the windows `x[0, :, s : s + window]` for s in `starts`.

        `x` is (1, C, T) (attempts concatenated along time); the default cuts the windows
        out (one gather, no Python loop) and calls `forward`.
        """
        if x.ndim != 3 or x.shape[0] != 1:
            raise ValueError(f"window_logits expects x of shape (1, C, T), got {tuple(x.shape)}")
        idx = starts[:, None] + torch.arange(self.window, device=x.device)[None, :]
        windows = x[0][:, idx].permute(1, 0, 2)  # (N, C, window)
        return self(windows)

    def forward_stream(self, x: torch.Tensor, chunk: int = 4096) -> torch.Tensor:
        """Logits (B, 2, T - window + 1) of every stride-1 window of `x` (B, C, T).

        Column k belongs to the window of samples k .. k + window - 1 (it is the
        decision available at sample k + window - 1). The default evaluates the windows
        in chunks; models with shared structure override it.
        """
        n = x.shape[-1] - self.window + 1
        if n < 1:
            raise ValueError(f"stream of {x.shape[-1]} samples is shorter than the window")
        outs = []
        for b in range(x.shape[0]):
            cols = []
            for lo in range(0, n, chunk):
                starts = torch.arange(lo, min(n, lo + chunk), device=x.device)
                cols.append(self.window_logits(x[b : b + 1], starts))
            outs.append(torch.cat(cols).T)
        return torch.stack(outs)
