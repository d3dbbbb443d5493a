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
it). A model file can hold nothing but numbers and text, and `load` trusts none of it:
the header's keys and types (the estimator's arguments through
`preempt.models.registry`'s schema), the arrays' names, dtypes, shapes and values
against each other and the header (aeon's numba transform indexes with them unchecked),
each failure one `RocketFileError` line naming the file and the key.
"""

from __future__ import annotations

import json
import zipfile
from pathlib import Path
from typing import Any

import aeon
import numpy as np
from aeon.classification.convolution_based import MiniRocketClassifier
from aeon.transformations.collection.convolution_based._minirocket import (
    MiniRocket,
    _static_transform_multi,
)
from dvclive import Live
from numba import get_num_threads, set_num_threads

from preempt import io
from preempt.errors import UserError
from preempt.models.arguments import (
    CHANNELS,
    WINDOW,
    ModelConfigError,
    Param,
    check_arguments,
    one_line,
    show,
)

#: bumped when the saved layout changes; `load` refuses other versions
FORMAT = "preempt-minirocket-v1"
_PARAM_KEYS = (
    "n_channels_per_combination",
    "channel_indices",
    "dilations",
    "n_features_per_dilation",
    "biases",
)
#: every array of a saved model with the dtype `save` writes (1-D each; `load` wants these)
_ARRAYS = dict(zip(_PARAM_KEYS, (np.int32,) * 4 + (np.float32,), strict=True)) | {
    "scale": np.float64,
    "coef": np.float64,
    "intercept": np.float64,
}
_HEADER_KEYS = ("format", "aeon", "estimator", "extra")
#: the estimator's constructor arguments (its config, the header's `estimator`)
ARGUMENTS = {
    "in_channels": CHANNELS,
    "window": WINDOW,
    "n_kernels": Param(int, 84, 100_000),
    "max_dilations_per_kernel": Param(int, 1, 1024),
    "seed": Param(int, 0, 2**32 - 1),
    "n_jobs": Param(int, -1, 1024),
}
#: MiniRocket's fixed kernels (aeon: the 84 choices of 3 of its 9 weights)
_KERNELS = 84
#: the most bytes a model file's arrays may take once read (10,000 kernels: ~0.3 MB)
MAX_BYTES = 64 * 2**20


class RocketFileError(UserError, ValueError):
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
        """(estimator, header) from a `save`d file; never unpickles, checks everything."""
        path = Path(path)
        arrays = _read_arrays(path)
        header = _parse_header(arrays.pop("header"), path)
        _require_keys(arrays, tuple(_ARRAYS), f"{path}: archive")
        try:
            kwargs = check_arguments(
                ARGUMENTS,
                header["estimator"],
                f"{path}: header.estimator",
                f"{cls.__module__}.{cls.__qualname__}",
                complete=True,
            )
        except ModelConfigError as err:
            raise RocketFileError(str(err)) from err
        model = cls(**kwargs)
        model._check_arrays(arrays, path)
        model._params = tuple(np.ascontiguousarray(arrays[k]) for k in _PARAM_KEYS)
        model._scale, model._coef = arrays["scale"], arrays["coef"]
        model._intercept = float(arrays["intercept"][0])
        return model, header

    def _check_arrays(self, arrays: dict[str, np.ndarray], path: Path) -> None:
        """Refuse arrays that do not fit each other or this estimator's header: aeon's
        numba transform indexes channels, features and biases with them unchecked."""

        def need(ok: Any, key: str, what: str) -> None:
            if not ok:
                raise RocketFileError(f"{path}: array {key} must hold {what}")

        for key, dtype in _ARRAYS.items():
            a = arrays[key]
            got = f"{a.ndim}-D {a.dtype}"
            need(a.dtype == dtype and a.ndim == 1, key, f"1-D {np.dtype(dtype)}, not {got}")
        n_comb, chans, dil, per_dil = (arrays[k] for k in _PARAM_KEYS[:4])
        need(
            1 <= dil.size <= self.max_dilations_per_kernel
            and dil.min() >= 1
            and 8 * int(dil.max()) < self.window,
            "dilations",
            "1 to max_dilations_per_kernel entries in [1, (window - 1) / 8]",
        )
        n_features = _KERNELS * int(per_dil.sum(dtype=np.int64))
        need(
            per_dil.size == dil.size and per_dil.min() >= 1 and n_features <= self.n_kernels,
            "n_features_per_dilation",
            "one entry >= 1 per dilation, 84 x their sum <= n_kernels",
        )
        need(
            n_comb.size == _KERNELS * dil.size
            and n_comb.min() >= 1
            and n_comb.max() <= min(self.in_channels, 9),
            "n_channels_per_combination",
            "84 entries per dilation in [1, min(in_channels, 9)]",
        )
        need(
            chans.size == int(n_comb.sum(dtype=np.int64))
            and chans.min() >= 0
            and chans.max() < self.in_channels,
            "channel_indices",
            "sum(n_channels_per_combination) entries in [0, in_channels)",
        )
        for key in ("biases", "scale", "coef"):
            need(
                arrays[key].size == n_features and np.isfinite(arrays[key]).all(),
                key,
                "one finite entry per feature (84 x sum(n_features_per_dilation))",
            )
        need((arrays["scale"] > 0).all(), "scale", "positive entries")
        intercept = arrays["intercept"]
        need(intercept.size == 1 and np.isfinite(intercept).all(), "intercept", "one finite entry")


def _read_arrays(path: Path) -> dict[str, np.ndarray]:
    """Every array of an `.npz` (no pickle; at most MAX_BYTES once read); `header` required."""
    if not path.is_file():
        raise RocketFileError(f"{path}: no MiniRocket model file")
    unreadable = (OSError, ValueError, EOFError, zipfile.BadZipFile)
    try:
        with zipfile.ZipFile(path) as archive:
            size = sum(info.file_size for info in archive.infolist())
    except unreadable as err:
        raise RocketFileError(f"{path}: not a MiniRocket .npz ({one_line(err)})") from err
    if size > MAX_BYTES:
        raise RocketFileError(f"{path}: {size:,} bytes of arrays (at most {MAX_BYTES:,})")
    try:
        data = np.load(path, allow_pickle=False)
    except unreadable as err:
        raise RocketFileError(f"{path}: not a MiniRocket .npz ({one_line(err)})") from err
    arrays: dict[str, np.ndarray] = {}
    with data:
        for key in data.files:
            try:
                arrays[key] = data[key]
            except unreadable as err:  # an object array among them: it would need pickle
                raise RocketFileError(
                    f"{path}: array {show(key)} unreadable ({one_line(err)})"
                ) from err
    if "header" not in arrays:
        raise RocketFileError(f"{path}: lacks the header (not a MiniRocket export)")
    return arrays


def _require_keys(found: dict[str, Any], keys: tuple[str, ...], where: str) -> None:
    """Refuse `found` unless its keys are exactly `keys`."""
    missing = [k for k in keys if k not in found]
    unexpected = sorted(str(k) for k in found if k not in keys)
    if missing:
        raise RocketFileError(f"{where} lacks {missing}")
    if unexpected:
        raise RocketFileError(f"{where} holds unexpected {show(unexpected)}")


def _no_constant(name: str) -> Any:
    raise ValueError(f"{name} is not a number a model file may hold")


def _parse_header(raw: np.ndarray, path: Path) -> dict[str, Any]:
    """The JSON header: an object with `_HEADER_KEYS` only, this `FORMAT`, no NaN."""
    if raw.dtype.kind != "U" or raw.shape != ():
        raise RocketFileError(
            f"{path}: header must be one JSON string, got {raw.dtype} {raw.shape}"
        )
    try:
        header = json.loads(str(raw), parse_constant=_no_constant)
    except (ValueError, RecursionError) as err:
        raise RocketFileError(f"{path}: header is not valid JSON ({one_line(err)})") from err
    if not isinstance(header, dict):
        raise RocketFileError(f"{path}: header must be a JSON object, got {type(header).__name__}")
    if header.get("format") != FORMAT:
        raise RocketFileError(
            f"{path}: header.format = {header.get('format')!r:.60}, expected {FORMAT}"
        )
    _require_keys(header, _HEADER_KEYS, f"{path}: header")
    if not isinstance(header["aeon"], str):
        raise RocketFileError(f"{path}: header.aeon must be a version string")
    if not isinstance(header["extra"], dict):
        raise RocketFileError(f"{path}: header.extra must be a JSON object")
    return header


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

    with io.atomic_dir(out_dir) as tmp:
        model.save(tmp / "model.npz", extra={"model": params["model"]})
    if work_dir is not None:
        Path(work_dir).mkdir(parents=True, exist_ok=True)
        io.write_text(
            Path(work_dir) / "README.txt", "MiniRocket is fitted in one pass: no checkpoints.\n"
        )
    if live_dir is not None:
        with Live(dir=str(live_dir), save_dvc_exp=False, dvcyaml=None) as live:
            for key, value in metrics.items():
                if key.startswith("val_") and isinstance(value, int | float):
                    live.log_metric(f"val/{key.removeprefix('val_')}", float(value))
            live.next_step()
    return [Path(out_dir) / "model.npz"]
