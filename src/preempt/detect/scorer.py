"""Probabilities for windows of raw F/T samples: what both detectors ask of a model.

A `Scorer` wraps a trained window classifier with the normalisation it was trained with
(the `Detector` that `preempt.train` exports folds mean and std in), so the detectors
feed it raw samples exactly as the robot reads them. Two questions are asked of it:
`stream_probs` (every stride-1 window of a stretch of samples: the offline detector, one
`forward_stream` pass) and `window_probs` (a batch of whole windows: the online
fallback and the naive baseline).

`load_scorer` reads the train stage's `model.pt` (weights + model config) with
`torch.load(weights_only=True)` and builds the network only from `preempt.models`; a
MiniRocket export (`model.npz`: arrays and a JSON header, no pickle) gives a
`RocketScorer`. A model whose config sets `decision_period: k > 1` (conf/model: the
rivals that are too slow to score every 20 ms step offline) is wrapped in a
`PeriodicScorer`: its network runs on every k-th window only and each output is held
for k steps, which is what a robot classifying every k-th sample would see; the first
crossing then always lies on an evaluated step.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import numpy as np

#: the only modules a checkpoint's `_target_` may name (no arbitrary callables from a file)
ALLOWED_TARGET_PREFIX = "preempt.models."


class ModelFileError(ValueError):
    """A model file is missing, not a `preempt train` export, or names a foreign class."""


class Scorer(Protocol):
    """A window classifier on raw samples: column 0 = P(success), 1 = P(failure)."""

    window: int
    in_channels: int

    def stream_probs(self, ft: np.ndarray) -> np.ndarray:
        """(n - window + 1, 2) probabilities of every window of `ft` (n, C)."""
        ...

    def window_probs(self, windows: np.ndarray) -> np.ndarray:
        """(N, 2) probabilities of windows (N, C, window)."""
        ...


@dataclass(eq=False)
class TorchScorer:
    """A `preempt.models.WindowClassifier` plus per-channel mean and std (C,)."""

    model: Any  # WindowClassifier (torch.nn.Module), kept in eval mode
    mean: np.ndarray
    std: np.ndarray
    config_period: int = 1  # the model config's decision_period (load_scorer applies it)

    def __post_init__(self) -> None:
        self.model.eval()
        self.window = int(self.model.window)
        self.in_channels = int(self.model.in_channels)
        self.mean = np.asarray(self.mean, dtype=np.float32).reshape(-1)
        self.std = np.asarray(self.std, dtype=np.float32).reshape(-1)
        if self.mean.shape != (self.in_channels,) or self.std.shape != (self.in_channels,):
            raise ValueError(f"mean and std must have {self.in_channels} entries")
        if (self.std <= 0).any():
            raise ValueError("std must be positive")

    def _normalise(self, x: np.ndarray) -> Any:
        """(..., C, n) raw samples -> the normalised float32 tensor the model was trained on."""
        import torch

        x = torch.from_numpy(np.ascontiguousarray(x, dtype=np.float32))
        mean = torch.from_numpy(self.mean)[:, None]
        return (x - mean) / torch.from_numpy(self.std)[:, None]

    def stream_probs(self, ft: np.ndarray) -> np.ndarray:
        import torch

        ft = np.asarray(ft)
        if ft.ndim != 2 or ft.shape[1] != self.in_channels:
            raise ValueError(f"ft must be (n, {self.in_channels}), got {ft.shape}")
        if ft.shape[0] < self.window:
            return np.empty((0, 2))
        with torch.no_grad():
            x = self._normalise(ft.T)[None]  # (1, C, n)
            logits = self.model.forward_stream(x)[0].T  # (n - window + 1, 2)
            return torch.softmax(logits, dim=-1).double().numpy()

    def window_probs(self, windows: np.ndarray) -> np.ndarray:
        import torch

        with torch.no_grad():
            x = self._normalise(windows)
            return torch.softmax(self.model(x), dim=-1).double().numpy()


def untrained_scorer(net: dict[str, Any], seed: int = 0, logit_scale: float = 1.0) -> TorchScorer:
    """A seeded random network from a `model.net` config (timing, tests).

    `logit_scale` multiplies the output layer so that an untrained network is confident
    (and so crosses thresholds) at varying steps; 1.0 leaves it as initialised.
    """
    import torch

    model = build_net(net, seed)
    out = getattr(model, "out", None)
    if logit_scale != 1.0 and isinstance(out, torch.nn.Linear):
        with torch.no_grad():
            out.weight.mul_(logit_scale)
            out.bias.mul_(logit_scale)
    c = int(model.in_channels)
    return TorchScorer(model, np.zeros(c, np.float32), np.ones(c, np.float32))


def build_net(net: dict[str, Any], seed: int = 0) -> Any:
    """Instantiate a `model.net` config whose `_target_` lies in `preempt.models`."""
    import torch
    from hydra.utils import instantiate

    target = net.get("_target_") if isinstance(net, dict) else None
    if not isinstance(target, str) or not target.startswith(ALLOWED_TARGET_PREFIX):
        raise ModelFileError(
            f"model.net._target_ = {target!r}: only classes in {ALLOWED_TARGET_PREFIX}* are built"
        )
    torch.manual_seed(seed)
    model = instantiate(net, _convert_="all")
    if not isinstance(model, torch.nn.Module):
        raise ModelFileError(f"{target} is not a torch model; the detectors need one")
    return model.eval()


#: the MiniRocket export's file name (beside, or instead of, model.pt)
ROCKET_FILE = "model.npz"


def _strided_windows(ft: np.ndarray, starts: np.ndarray, window: int) -> np.ndarray:
    """(N, C, window) copies of the windows of `ft` (n, C) starting at `starts`."""
    from numpy.lib.stride_tricks import sliding_window_view

    view = sliding_window_view(ft, window, axis=0)  # (n - window + 1, C, window), no copy
    return np.ascontiguousarray(view[starts])


@dataclass(eq=False)
class RocketScorer:
    """A fitted `preempt.models.rocket.MiniRocketWindows` on raw samples (no normalisation:
    MiniRocket's biases are fitted on raw windows and its scaler is folded into the ridge)."""

    model: Any  # MiniRocketWindows
    batch: int = 1024

    def __post_init__(self) -> None:
        self.window = int(self.model.window)
        self.in_channels = int(self.model.in_channels)

    def window_probs(self, windows: np.ndarray) -> np.ndarray:
        windows = np.asarray(windows)
        out = [
            self.model.predict_proba(windows[lo : lo + self.batch])
            for lo in range(0, windows.shape[0], self.batch)
        ]
        return np.concatenate(out) if out else np.empty((0, 2))

    def stream_probs(self, ft: np.ndarray) -> np.ndarray:
        ft = np.asarray(ft)
        if ft.ndim != 2 or ft.shape[1] != self.in_channels:
            raise ValueError(f"ft must be (n, {self.in_channels}), got {ft.shape}")
        n = ft.shape[0] - self.window + 1
        if n < 1:
            return np.empty((0, 2))
        out = np.empty((n, 2))
        for lo in range(0, n, self.batch):
            starts = np.arange(lo, min(n, lo + self.batch))
            out[starts] = self.model.predict_proba(_strided_windows(ft, starts, self.window))
        return out


@dataclass(eq=False)
class PeriodicScorer:
    """Score every `period`-th window only and hold each output for `period` steps.

    Column k of `stream_probs` is the output of window k - (k mod period): the decision
    rule can cross only where the network ran, so a decision period of k samples is
    evaluated exactly, at 1/k of the cost. The first window of a trace is always scored.
    """

    inner: Any  # a Scorer
    period: int
    batch: int = 1024

    def __post_init__(self) -> None:
        if isinstance(self.period, bool) or not isinstance(self.period, int) or self.period < 1:
            raise ValueError(f"decision_period = {self.period!r}: must be an integer >= 1")
        self.window = int(self.inner.window)
        self.in_channels = int(self.inner.in_channels)
        self.decision_period = self.period

    def window_probs(self, windows: np.ndarray) -> np.ndarray:
        return self.inner.window_probs(windows)

    def stream_probs(self, ft: np.ndarray) -> np.ndarray:
        if self.period == 1:
            return self.inner.stream_probs(ft)
        ft = np.asarray(ft)
        if ft.ndim != 2 or ft.shape[1] != self.in_channels:
            raise ValueError(f"ft must be (n, {self.in_channels}), got {ft.shape}")
        n = ft.shape[0] - self.window + 1
        if n < 1:
            return np.empty((0, 2))
        starts = np.arange(0, n, self.period)
        probs = np.concatenate(
            [
                self.inner.window_probs(
                    _strided_windows(ft, starts[lo : lo + self.batch], self.window)
                )
                for lo in range(0, starts.size, self.batch)
            ]
        )
        return np.repeat(probs, self.period, axis=0)[:n]


def with_period(scorer: Any, period: int | None) -> Any:
    """`scorer`, or a `PeriodicScorer` around it where `period` > 1."""
    period = 1 if period is None else int(period)
    return PeriodicScorer(scorer, period) if period > 1 else scorer


def load_scorer(path: str | Path, decision_period: int | None = None) -> Any:
    """The detector exported by `preempt train` (OUT/model.pt, or OUT/model.npz for
    MiniRocket); `decision_period` overrides the model config's `decision_period`."""
    path = Path(path)
    if path.is_dir():
        path = path / "model.pt" if (path / "model.pt").is_file() else path / ROCKET_FILE
    if not path.is_file() and path.suffix == ".pt" and (path.parent / ROCKET_FILE).is_file():
        path = path.parent / ROCKET_FILE  # a MiniRocket export has no model.pt
    if path.suffix == ".npz" and path.is_file():
        return _load_rocket(path, decision_period)
    scorer = _load_torch(path)
    return with_period(scorer, decision_period if decision_period else scorer.config_period)


def _load_rocket(path: Path, decision_period: int | None) -> Any:
    from preempt.models.rocket import MiniRocketWindows, RocketFileError

    try:
        model, header = MiniRocketWindows.load(path)
    except RocketFileError as err:
        raise ModelFileError(str(err)) from err
    config = header.get("extra", {}).get("model", {})
    period = decision_period if decision_period else config.get("decision_period", 1)
    return with_period(RocketScorer(model), period)


def _load_torch(path: Path) -> TorchScorer:
    import torch

    if not path.is_file():
        raise ModelFileError(f"{path}: no model file; run `dvc repro train` (writes models/)")
    try:
        ckpt = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as err:  # torch raises several types for unreadable files
        raise ModelFileError(f"{path}: not a torch checkpoint ({err})") from err
    if not isinstance(ckpt, dict) or "state_dict" not in ckpt or "model" not in ckpt:
        raise ModelFileError(
            f"{path}: expected {{'state_dict', 'model'}} as `preempt train` writes; re-export it"
        )
    net = ckpt["model"].get("net") if isinstance(ckpt["model"], dict) else None
    if not isinstance(net, dict):
        raise ModelFileError(f"{path}: 'model' lacks the 'net' config")
    model = build_net(net)
    state = dict(ckpt["state_dict"])
    try:
        mean, std = state.pop("mean"), state.pop("std")
        model.load_state_dict({k.removeprefix("model."): v for k, v in state.items()})
    except (KeyError, RuntimeError) as err:
        raise ModelFileError(f"{path}: weights do not fit {net['_target_']} ({err})") from err
    period = int(ckpt["model"].get("decision_period") or 1)
    return TorchScorer(model, mean.numpy().reshape(-1), std.numpy().reshape(-1), period)
