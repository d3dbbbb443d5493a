"""Probabilities for windows of raw F/T samples: what both detectors ask of a model.

A `Scorer` wraps a trained window classifier with the normalisation it was trained with
(the `Detector` that `preempt.train` exports folds mean and std in), so the detectors
feed it raw samples exactly as the robot reads them. Two questions are asked of it:
`stream_probs` (every stride-1 window of a stretch of samples: the offline detector, one
`forward_stream` pass) and `window_probs` (a batch of whole windows: the online
fallback and the naive baseline).

`load_scorer` reads the train stage's `model.pt` (weights + model config) with
`torch.load(weights_only=True)` and builds the network through
`preempt.models.registry` (an exact class map and argument schema; a config read from a
file is never instantiated, so a model file cannot run code); a MiniRocket export
(`model.npz`: arrays and a JSON header, no pickle) gives a `RocketScorer`. Every
problem with a model file is one `ModelFileError` line naming the file and the key.

A model whose config sets `decision_period: k > 1` (conf/model: the rivals that are too
slow to score every 20 ms step offline) is wrapped in a `PeriodicScorer`: its network
runs on every k-th window only and each output is held for k steps, which is what a
robot classifying every k-th sample would see; the first crossing then always lies on an
evaluated step.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import numpy as np
import torch
from numpy.lib.stride_tricks import sliding_window_view

from preempt.errors import UserError
from preempt.models.arguments import ModelConfigError, one_line
from preempt.models.registry import build_net as build_registered
from preempt.models.rocket import MiniRocketWindows, RocketFileError

#: the longest decision period a model config may ask for (samples; 1 = every window)
MAX_DECISION_PERIOD = 100_000


class ModelFileError(UserError, ValueError):
    """A model file is missing, not a `preempt train` export, or names a foreign class,
    argument or value; one line (`preempt` prints it and exits 2)."""


def _config_period(config: dict[str, Any], where: str) -> int:
    """`config["decision_period"]` (absent or null: 1), an int in [1, MAX_DECISION_PERIOD]."""
    value = config.get("decision_period")
    if value is None:
        return 1
    if isinstance(value, bool) or not isinstance(value, int):
        raise ModelFileError(f"{where}.decision_period = {value!r:.60}: must be an int")
    if not 1 <= value <= MAX_DECISION_PERIOD:
        raise ModelFileError(
            f"{where}.decision_period = {value}: must be in [1, {MAX_DECISION_PERIOD}]"
        )
    return value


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
        if not (np.isfinite(self.mean).all() and np.isfinite(self.std).all()):
            raise ValueError("mean and std must be finite")
        if (self.std <= 0).any():
            raise ValueError("std must be positive")

    def _normalise(self, x: np.ndarray) -> Any:
        """(..., C, n) raw samples -> the normalised float32 tensor the model was trained on."""
        x = torch.from_numpy(np.ascontiguousarray(x, dtype=np.float32))
        mean = torch.from_numpy(self.mean)[:, None]
        return (x - mean) / torch.from_numpy(self.std)[:, None]

    def stream_probs(self, ft: np.ndarray) -> np.ndarray:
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
        with torch.no_grad():
            x = self._normalise(windows)
            return torch.softmax(self.model(x), dim=-1).double().numpy()


def untrained_scorer(
    net: Mapping[str, Any], seed: int = 0, logit_scale: float = 1.0
) -> TorchScorer:
    """A seeded random network from a `model.net` config (timing, tests).

    `logit_scale` multiplies the output layer so that an untrained network is confident
    (and so crosses thresholds) at varying steps; 1.0 leaves it as initialised.
    """
    model = build_net(net, seed)
    out = getattr(model, "out", None)
    if logit_scale != 1.0 and isinstance(out, torch.nn.Linear):
        with torch.no_grad():
            out.weight.mul_(logit_scale)
            out.bias.mul_(logit_scale)
    c = int(model.in_channels)
    return TorchScorer(model, np.zeros(c, np.float32), np.ones(c, np.float32))


def build_net(net: Mapping[str, Any], seed: int = 0, where: str = "model.net") -> Any:
    """The torch network of a `model.net` config, seeded, in eval mode.

    Built by `preempt.models.registry.build_net` (exact class names, checked plain
    arguments, never Hydra's `instantiate`); raises its `ModelConfigError` naming `where`.
    """
    torch.manual_seed(seed)
    model = build_registered(net, where)
    if not isinstance(model, torch.nn.Module):
        raise ModelConfigError(
            f"{where}._target_ = {net['_target_']}: not a torch model; the detectors need one"
        )
    return model.eval()


#: the MiniRocket export's file name (beside, or instead of, model.pt)
ROCKET_FILE = "model.npz"


def _strided_windows(ft: np.ndarray, starts: np.ndarray, window: int) -> np.ndarray:
    """(N, C, window) copies of the windows of `ft` (n, C) starting at `starts`."""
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
    try:
        model, header = MiniRocketWindows.load(path)
    except RocketFileError as err:
        raise ModelFileError(str(err)) from err
    config = header["extra"].get("model", {})  # `load` checked that `extra` is a mapping
    if not isinstance(config, dict):
        raise ModelFileError(f"{path}: header.extra.model must be a mapping")
    period = decision_period or _config_period(config, f"{path}: header.extra.model")
    return with_period(RocketScorer(model), period)


def _load_torch(path: Path) -> TorchScorer:
    if not path.is_file():
        raise ModelFileError(f"{path}: no model file; run `dvc repro train` (writes models/)")
    try:
        ckpt = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as err:  # torch raises several types for unreadable or pickled files
        raise ModelFileError(
            f"{path}: not a weights-only torch checkpoint ({one_line(err)})"
        ) from err
    if not isinstance(ckpt, dict) or "state_dict" not in ckpt or "model" not in ckpt:
        raise ModelFileError(
            f"{path}: expected {{'state_dict', 'model'}} as `preempt train` writes; re-export it"
        )
    config = ckpt["model"]
    net = config.get("net") if isinstance(config, dict) else None
    if not isinstance(net, dict):
        raise ModelFileError(f"{path}: 'model' lacks the 'net' config")
    try:
        model = build_net(net, where=f"{path}: model.net")
    except ModelConfigError as err:
        raise ModelFileError(str(err)) from err
    state = ckpt["state_dict"]
    if not isinstance(state, dict) or not all(
        isinstance(k, str) and isinstance(v, torch.Tensor) for k, v in state.items()
    ):
        raise ModelFileError(f"{path}: state_dict must map names to tensors")
    state = dict(state)
    period = _config_period(config, f"{path}: model")
    try:
        mean, std = state.pop("mean"), state.pop("std")
        model.load_state_dict({k.removeprefix("model."): v for k, v in state.items()})
        return TorchScorer(model, mean.numpy().reshape(-1), std.numpy().reshape(-1), period)
    except (KeyError, RuntimeError, ValueError, TypeError) as err:
        raise ModelFileError(
            f"{path}: weights do not fit {net['_target_']} ({one_line(err)})"
        ) from err
