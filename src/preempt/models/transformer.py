"""A small transformer rival: patches of the window as tokens, mean-pooled encoder output.

Patching (a strided convolution) keeps the sequence short (350 / 10 = 35 tokens), so
attention is cheap on a CPU; a learned position embedding tells the encoder where in the
window each patch lies, which matters because the window's end is "now".
"""

from __future__ import annotations

import torch
from torch import nn

from preempt.models.base import WindowClassifier


class PatchTransformer(WindowClassifier):
    """Conv patch embedding -> TransformerEncoder(layers) -> mean over tokens -> Linear(2)."""

    def __init__(
        self,
        in_channels: int = 6,
        window: int = 350,
        patch: int = 10,
        d_model: int = 32,
        heads: int = 4,
        layers: int = 2,
        ff: int = 64,
        dropout: float = 0.1,
        n_classes: int = 2,
    ) -> None:
        super().__init__(in_channels, window)
        if window % patch:
            raise ValueError(f"window {window} must be a multiple of patch {patch}")
        self.embed = nn.Conv1d(in_channels, d_model, kernel_size=patch, stride=patch)
        self.position = nn.Parameter(torch.zeros(1, window // patch, d_model))
        layer = nn.TransformerEncoderLayer(
            d_model, heads, ff, dropout=dropout, batch_first=True, norm_first=True
        )
        self.encoder = nn.TransformerEncoder(layer, layers, enable_nested_tensor=False)
        self.out = nn.Linear(d_model, n_classes)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """Logits (N, 2) of windows (N, C, window)."""
        self.check_windows(x)
        tokens = self.embed(x).transpose(1, 2) + self.position
        return self.out(self.encoder(tokens).mean(dim=1))
