"""Pretraining on the simulator's attempts, then fine-tuning on the real ones.

Issue 17 asks whether more signal helps. The simulated cell (stage `collect`) gives 250
training attempts in the dataset's layout, labelled by the simulator itself, at no cost
to a real robot. Stage `crossfit_pretrain` first fits a network on them
(`simulated_store`, then the train stage's own `fit` with the same parameters and its own
validation split of the simulated attempts). The network's weights (`net_state`) then
start every fold's fit of a cross-fit on the real attempts (`fit(init_state=...)`). The
standardisation is re-estimated on each fold's real windows; only the network's weights
carry over. Compared paired with the plain cross-fit of the same folds, this measures
what the simulator's attempts add, with the same budget of epochs on the real ones.
MiniRocket has no weights to carry over.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Any

import torch

from preempt.data.preprocess import Settings, build_store
from preempt.data.store import Store


def simulated_store(raw: Path, data: dict[str, Any]) -> Store:
    """The training experiment of stage collect's raw folder, preprocessed in memory as
    the preprocess stage would (params `data`: folder names, contact rule)."""
    settings = Settings.from_params(data)
    training = {"training": settings.experiments["training"]}
    return build_store(raw, replace(settings, experiments=training, workers=1))


def net_state(trained: Any) -> dict[str, torch.Tensor]:
    """The network's weights of a fitted LightningModule (not its standardisation)."""
    net = getattr(trained, "model", None)
    if not isinstance(net, torch.nn.Module):
        raise ValueError("pretraining needs a torch network; this model has no weights")
    return {k: v.detach().clone() for k, v in net.state_dict().items()}
