"""A recurrent rival to the FCN: a GRU over the window, classified from its last state.

The paper cites GRU/LSTM failure predictors and prefers the simpler FCN; this is the GRU
side of that comparison. It has no stream shortcut (its state depends on where the
window starts), so training and validation cut windows out (see `WindowClassifier`).
"""

from __future__ import annotations

import torch
from torch import nn

from preempt.models.base import WindowClassifier


class GRUClassifier(WindowClassifier):
    """GRU(hidden, layers) over the window's samples -> Linear(2) on the last hidden state."""

    def __init__(
        self,
        in_channels: int = 6,
        window: int = 350,
        hidden: int = 32,
        layers: int = 1,
        dropout: float = 0.0,
        n_classes: int = 2,
    ) -> None:
        super().__init__(in_channels, window)
        self.gru = nn.GRU(
            in_channels,
            hidden,
            num_layers=layers,
            batch_first=True,
            dropout=dropout if layers > 1 else 0.0,
        )
        self.out = nn.Linear(hidden, n_classes)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """Logits (N, 2) of windows (N, C, window)."""
        self.check_windows(x)
        _, h = self.gru(x.transpose(1, 2))  # h: (layers, N, hidden)
        return self.out(h[-1])
