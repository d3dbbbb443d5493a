"""The dilated fully convolutional network (FCN) of the paper, and its stream form.

Per window (the paper, following the authors' Keras code): Conv1D(f1, k1, dilation d1,
ReLU, valid) -> Conv1D(f2, k2, dilation d2, ReLU, valid) -> MaxPool1D(pool) (stride =
pool, floor) -> Flatten -> Dense(hidden, ReLU) -> Dropout -> Dense(2) (softmax in the
loss). Flatten is Keras' order, time-major with channels last (flat index j * f2 + c), so
weights exported from the authors' model map one to one onto `dense.weight`.

Stream form (why it exists): the detector runs on every stride-1 window of an attempt,
and training sees every stride-1 window too. Neighbouring windows share almost all of
their convolution outputs, so instead of evaluating half a million windows separately,
`features` runs the convolutions once per sample of a whole attempt and max-pools at
stride 1 (kernel `pool`); window s then reads pooled columns s, s + pool, ..., s + pool *
(P - 1), where P is the per-window pooled length. `forward_stream` applies the dense
layer as a convolution with dilation `pool` and kernel P over that stream (the dense
weight viewed as a conv kernel, so weights are shared, not copied) and Dense(2) as a 1x1
convolution. `window_logits` gathers only the wanted windows' pooled columns and applies
the dense layers to them: what training uses.
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
import torch.nn.functional as nnf
from torch import nn

from preempt.models.base import WindowClassifier


class DilatedFCN(WindowClassifier):
    """Two dilated convolutions, a max-pool, a dense layer with dropout, two logits."""

    def __init__(
        self,
        in_channels: int = 6,
        window: int = 350,
        filters: Sequence[int] = (16, 16),
        kernels: Sequence[int] = (4, 4),
        dilations: Sequence[int] = (4, 8),
        pool: int = 4,
        hidden: int = 50,
        dropout: float = 0.5,
        n_classes: int = 2,
    ) -> None:
        super().__init__(in_channels, window)
        if not len(filters) == len(kernels) == len(dilations) >= 1:
            raise ValueError("filters, kernels and dilations must be equally long (>= 1)")
        convs = []
        c_in = in_channels
        self.span = 1  # samples one conv-stack output depends on
        for f, k, d in zip(filters, kernels, dilations, strict=True):
            convs.append(nn.Conv1d(c_in, f, kernel_size=k, dilation=d))
            self.span += (k - 1) * d
            c_in = f
        self.convs = nn.ModuleList(convs)
        self.pool = pool
        conv_len = window - self.span + 1
        self.pooled_len = conv_len // pool  # Keras MaxPool1D: stride = pool, floor
        if self.pooled_len < 1:
            raise ValueError(f"window {window} too short for the receptive field {self.span}")
        self.channels = c_in
        self.dense = nn.Linear(self.pooled_len * c_in, hidden)
        self.dropout = nn.Dropout(dropout)
        self.out = nn.Linear(hidden, n_classes)

    def _convs(self, x: torch.Tensor) -> torch.Tensor:
        for conv in self.convs:
            x = nnf.relu(conv(x))
        return x

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """Logits (N, 2) of windows (N, C, window): the per-window (Keras) network."""
        self.check_windows(x)
        h = nnf.max_pool1d(self._convs(x), self.pool)  # (N, f2, pooled_len)
        h = h.transpose(1, 2).flatten(1)  # Keras Flatten: time-major, channels last
        return self._head(h)

    def _head(self, flat: torch.Tensor) -> torch.Tensor:
        return self.out(self.dropout(nnf.relu(self.dense(flat))))

    def features(self, x: torch.Tensor) -> torch.Tensor:
        """The pooled stream (B, f2, T - span - pool + 2): convolutions once per sample."""
        return nnf.max_pool1d(self._convs(x), self.pool, stride=1)

    def window_logits(self, x: torch.Tensor, starts: torch.Tensor) -> torch.Tensor:
        """Logits (N, 2) of windows starting at `starts` of the stream `x` (1, C, T)."""
        if x.ndim != 3 or x.shape[0] != 1:
            raise ValueError(f"window_logits expects x of shape (1, C, T), got {tuple(x.shape)}")
        n = x.shape[-1] - self.window + 1
        if starts.numel() * 4 >= n:
            # Dense request (training on whole attempts, validation): one stream pass.
            return self.forward_stream(x)[0][:, starts].T
        pooled = self.features(x)[0].T  # (L, f2)
        taps = torch.arange(self.pooled_len, device=x.device) * self.pool
        flat = pooled[starts[:, None] + taps[None, :]].flatten(1)  # (N, P * f2), time-major
        return self._head(flat)

    def forward_stream(self, x: torch.Tensor, chunk: int = 0) -> torch.Tensor:
        """Logits (B, 2, T - window + 1) of every stride-1 window, in one pass.

        Equal to `forward` on each window (up to float rounding); dropout, when training,
        draws an independent mask per position, i.e. per window, as per-window training
        does. `chunk` is unused (kept for the interface).
        """
        n = x.shape[-1] - self.window + 1
        if n < 1:
            raise ValueError(f"stream of {x.shape[-1]} samples is shorter than the window")
        pooled = self.features(x)
        # dense.weight (hidden, P * f2) in time-major order -> conv kernel (hidden, f2, P)
        kernel = self.dense.weight.view(-1, self.pooled_len, self.channels).transpose(1, 2)
        h = nnf.relu(nnf.conv1d(pooled, kernel, self.dense.bias, dilation=self.pool))
        h = self.dropout(h)
        logits = nnf.conv1d(h, self.out.weight[:, :, None], self.out.bias)
        # The per-window pool drops the last conv_len % pool outputs; the stream can run
        # a few positions past the last full window, which are not windows: cut them.
        return logits[:, :, :n]
