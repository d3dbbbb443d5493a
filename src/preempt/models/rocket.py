"""MiniRocket (aeon) as a strong non-deep baseline for window classification.

It is not a torch module and is not trained by SGD: `fit` transforms a (seeded,
strided) subset of the training windows with 10,000 random convolution kernels and fits
a ridge classifier; the transform of all half-million stride-1 windows would not fit in
memory, so the model's `train_stride` thins them (docs/models.md). The outputs
follow the same convention as the torch models: column 0 = P(success), 1 = P(failure).

Persistence without pickle: `save` writes the fitted arrays (MiniRocket's channel
combinations, dilations, features per dilation and biases; the scaler's scale; the
ridge's coefficients and intercept) and a JSON header into one `.npz`; `load` reads it
with `allow_pickle=False` and scores with aeon's own numba transform on those arrays
plus a dot product, so a loaded model gives the fitted estimator's scores (a test pins
it). A model file can hold nothing but numbers and text.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

#: bumped when the saved layout changes; `load` refuses other versions
FORMAT = "preempt-minirocket-v1"
_PARAM_KEYS = (
    "n_channels_per_combination",
    "channel_indices",
    "dilations",
    "n_features_per_dilation",
    "biases",
)


class RocketFileError(ValueError):
    """A MiniRocket model file is missing, malformed or of another format version."""


class MiniRocketWindows:
    """aeon's MiniRocket + scaler + ridge on (N, C, window) float windows, labels 1 = failure."""

    def __init__(
        self,
        in_channels: int = 6,
        window: int = 350,
        n_kernels: int = 10000,
        max_dilations_per_kernel: int = 32,
        seed: int = 0,
        n_jobs: int = 1,
    ) -> None:
        self.in_channels = in_channels
        self.window = window
        self.n_kernels = n_kernels
        self.max_dilations_per_kernel = max_dilations_per_kernel
        self.seed = seed
        self.n_jobs = n_jobs
        self._clf: Any = None
        # the fitted arrays (from `fit` or `load`): MiniRocket parameters, scale, ridge
        self._params: tuple[np.ndarray, ...] | None = None
        self._scale: np.ndarray | None = None
        self._coef: np.ndarray | None = None
        self._intercept: float = 0.0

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
            n_jobs=self.n_jobs,
        )
        self._clf.fit(self._check(x), np.asarray(y).astype(int))
        classes = [int(c) for c in self._clf.classes_]
        if classes != [0, 1]:
            raise RuntimeError(f"MiniRocketWindows: fitted on classes {classes}, need [0, 1]")
        transformer, scaler, ridge = (step for _, step in self._clf.pipeline_.steps)
        self._params = tuple(np.asarray(a) for a in transformer.parameters)
        self._scale = np.asarray(scaler.scale_, dtype=np.float64)
        self._coef = np.asarray(ridge.coef_, dtype=np.float64).reshape(-1)
        self._intercept = float(np.asarray(ridge.intercept_).reshape(-1)[0])
        return self

    @property
    def fitted(self) -> bool:
        return self._params is not None

    def features(self, x: np.ndarray) -> np.ndarray:
        """MiniRocket features (N, F) of windows (N, C, window), aeon's numba transform."""
        from aeon.transformations.collection.convolution_based._minirocket import (
            MiniRocket,
            _static_transform_multi,
        )
        from numba import get_num_threads, set_num_threads

        if self._params is None:
            raise RuntimeError("MiniRocketWindows: call fit (or load) before scoring")
        x = self._check(x).astype(np.float32)
        prev = get_num_threads()
        set_num_threads(max(1, min(int(self.n_jobs), prev)))
        try:
            return _static_transform_multi(x, self._params, MiniRocket._indices)
        finally:
            set_num_threads(prev)

    def decision_function(self, x: np.ndarray) -> np.ndarray:
        """Ridge decision value (N,) of windows: > 0 means failure."""
        assert self._scale is not None and self._coef is not None
        feats = self.features(x).astype(np.float64)
        return feats @ (self._coef / self._scale) + self._intercept

    def predict_proba(self, x: np.ndarray) -> np.ndarray:
        """(N, 2) scores [P(success), P(failure)]: sigmoid of the ridge decision value.

        aeon's ridge gives hard 0/1 "probabilities", which make ROC AUC a single point;
        the sigmoid of the decision value ranks windows (AUC) and thresholds at 0.5
        exactly as the ridge decides, but it is not calibrated (log-loss means little).
        """
        decision = self.decision_function(x)
        p_fail = 1.0 / (1.0 + np.exp(-decision))
        return np.stack([1.0 - p_fail, p_fail], axis=1)

    def config(self) -> dict[str, Any]:
        """The constructor arguments (what `load` rebuilds the estimator from)."""
        return {
            "in_channels": int(self.in_channels),
            "window": int(self.window),
            "n_kernels": int(self.n_kernels),
            "max_dilations_per_kernel": int(self.max_dilations_per_kernel),
            "seed": int(self.seed),
            "n_jobs": int(self.n_jobs),
        }

    def save(self, path: str | Path, extra: dict[str, Any] | None = None) -> Path:
        """Write the fitted arrays and a JSON header (`extra`: e.g. the model config)."""
        import aeon

        from preempt import io

        if self._params is None:
            raise RuntimeError("MiniRocketWindows: nothing to save before fit")
        assert self._scale is not None and self._coef is not None
        header = {
            "format": FORMAT,
            "aeon": aeon.__version__,
            "estimator": self.config(),
            "extra": extra or {},
        }
        arrays = dict(zip(_PARAM_KEYS, self._params, strict=True))
        arrays |= {
            "scale": self._scale,
            "coef": self._coef,
            "intercept": np.asarray([self._intercept]),
            "header": np.asarray(json.dumps(header, sort_keys=True)),
        }
        path = Path(path)
        with io.atomic_path(path) as tmp, open(tmp, "wb") as fh:
            np.savez(fh, **arrays)
        return path

    @classmethod
    def load(cls, path: str | Path) -> tuple[MiniRocketWindows, dict[str, Any]]:
        """(estimator, header) from a `save`d file; never unpickles."""
        path = Path(path)
        if not path.is_file():
            raise RocketFileError(f"{path}: no MiniRocket model file")
        try:
            with np.load(path, allow_pickle=False) as data:
                arrays = {k: data[k] for k in data.files}
        except (OSError, ValueError) as err:
            raise RocketFileError(f"{path}: not a MiniRocket .npz ({err})") from err
        missing = {*_PARAM_KEYS, "scale", "coef", "intercept", "header"} - arrays.keys()
        if missing:
            raise RocketFileError(f"{path}: lacks {sorted(missing)}")
        header = json.loads(str(arrays["header"]))
        if header.get("format") != FORMAT:
            raise RocketFileError(f"{path}: format {header.get('format')!r}, expected {FORMAT}")
        model = cls(**header["estimator"])
        dtypes = (np.int32, np.int32, np.int32, np.int32, np.float32)
        model._params = tuple(
            np.ascontiguousarray(arrays[k], dtype=t)
            for k, t in zip(_PARAM_KEYS, dtypes, strict=True)
        )
        model._scale = arrays["scale"].astype(np.float64)
        model._coef = arrays["coef"].astype(np.float64)
        model._intercept = float(arrays["intercept"][0])
        n_features = int(model._params[3].sum()) * 84
        if model._coef.shape != (n_features,) or model._scale.shape != (n_features,):
            raise RocketFileError(f"{path}: {n_features} features but coef/scale do not match")
        return model, header


def export_stage_outputs(
    model: MiniRocketWindows,
    params: dict[str, Any],
    metrics: dict[str, Any],
    out_dir: Path,
    work_dir: Path | None = None,
    live_dir: Path | None = None,
) -> list[Path]:
    """What the `train` stage declares, for a MiniRocket run: `out_dir/model.npz` (the
    fitted arrays and the model config, no pickle), the work directory (no checkpoints:
    nothing is resumed) and one DVCLive step of the validation metrics, so that
    `dvc exp run -S model=minirocket` finds every output the torch models write."""
    from preempt import io

    with io.atomic_dir(out_dir) as tmp:
        model.save(tmp / "model.npz", extra={"model": params["model"]})
    if work_dir is not None:
        Path(work_dir).mkdir(parents=True, exist_ok=True)
        io.write_text(
            Path(work_dir) / "README.txt", "MiniRocket is fitted in one pass: no checkpoints.\n"
        )
    if live_dir is not None:
        from dvclive import Live

        with Live(dir=str(live_dir), save_dvc_exp=False, dvcyaml=None) as live:
            for key, value in metrics.items():
                if key.startswith("val_") and isinstance(value, int | float):
                    live.log_metric(f"val/{key.removeprefix('val_')}", float(value))
            live.next_step()
    return [Path(out_dir) / "model.npz"]
