"""One training run from composed parameters: what the `train` stage and each Hydra job do.

`fit(params, store, work_dir, ...)` builds `params.model.net` and `params.model.optimizer`
through `preempt.models.registry` (exact `_target_` maps, checked arguments, never Hydra's
`instantiate`: the one path a model file's config takes too), trains the network with
Lightning on the windows of the `training` experiment, re-validates the best checkpoint
and returns the metrics (its training seconds under `FIT_SECONDS`, for the caller's
timings record, never for an output); `export` writes the deployable artefacts.
Deterministic on CPU for a fixed seed: seeded everything, deterministic algorithms, no
data-loader workers, and a per-epoch plan of steps that depends on (seed, epoch) only,
which also makes resuming from `last.ckpt` continue the same run.
"""

from __future__ import annotations

import hashlib
import importlib.util
import json
import logging
import time
from io import BytesIO
from pathlib import Path
from typing import Any

import lightning.pytorch as pl
import numpy as np
import torch
from dvclive.lightning import DVCLiveLogger
from lightning.pytorch.callbacks import (
    Callback,
    EarlyStopping,
    LearningRateMonitor,
    ModelCheckpoint,
    TQDMProgressBar,
)

import preempt
from preempt import io
from preempt.models import count_parameters
from preempt.models.registry import build_net, build_optimizer
from preempt.training.data import (
    StoreLike,
    WindowDataModule,
    attempt_set,
    limited,
    split,
    window_starts,
)
from preempt.training.epoch_log import EpochLog
from preempt.training.module import WindowLitModule, evaluation_metrics

log = logging.getLogger(__name__)

CHECKPOINT_DIR = "checkpoints"
#: the key of `fit`'s metrics holding its training seconds (across resumes)
FIT_SECONDS = "fit_wall_s"


def _clean(metrics: dict[str, Any]) -> dict[str, Any]:
    """JSON-safe metrics (NaN -> None)."""
    out: dict[str, Any] = {}
    for k, v in metrics.items():
        if isinstance(v, float) and not np.isfinite(v):
            out[k] = None
        else:
            out[k] = v
    return out


def _stride(tcfg: dict[str, Any], mcfg: dict[str, Any], key: str) -> int:
    """`train.<key>` when set (not null), else the model's own choice."""
    value = tcfg[key]
    return int(mcfg[key] if value is None else value)


def _trainer_kwargs(tcfg: dict[str, Any], mcfg: dict[str, Any]) -> dict[str, Any]:
    """`train.trainer`, with `model.max_epochs` (where set) capping the epoch budget: the
    slow rivals get fewer epochs than the paper's 250, and train=ci stays small."""
    kwargs = dict(tcfg["trainer"])
    cap = mcfg.get("max_epochs")
    if cap is not None:
        kwargs["max_epochs"] = min(int(cap), int(kwargs["max_epochs"]))
    return kwargs


def build_model(params: dict[str, Any]) -> Any:
    """The network of `params.model.net`, built by `preempt.models.registry`."""
    return build_net(params["model"]["net"], where="model.net")


def fit(
    params: dict[str, Any],
    store: StoreLike,
    work_dir: Path,
    live_dir: Path | None = None,
    progress: bool = True,
    init_state: dict[str, torch.Tensor] | None = None,
    desc: str | None = None,
) -> tuple[dict[str, Any], Any]:
    """Train one model; returns (metrics, trained LightningModule or rocket model).
    `init_state`: network weights to start from instead of the seeded initialisation
    (fine-tuning a pretrained network, `preempt.training.pretrain`). `desc` names the fit
    in its epoch lines when there is no bar (default: the model's name)."""
    seed = int(params["seed"])
    tcfg, mcfg = params["train"], params["model"]
    pl.seed_everything(seed, workers=True, verbose=False)
    if tcfg["threads"]:
        torch.set_num_threads(int(tcfg["threads"]))
    model = build_model(params)
    if not isinstance(model, torch.nn.Module):
        if init_state is not None:
            raise ValueError(f"{mcfg['name']}: has no network weights to start from")
        return _fit_rocket(params, store, model), model
    if init_state is not None:
        model.load_state_dict(init_state)  # strict: the same network, every weight

    torch.use_deterministic_algorithms(bool(tcfg["deterministic"]))
    dm = _datamodule(params, store)
    standardize = bool(mcfg["standardize"])
    lit = WindowLitModule(
        model,
        build_optimizer(mcfg["optimizer"], where="model.optimizer"),
        batch_size=int(tcfg["batch_size"]),
        channel_mean=dm.channel_mean if standardize else None,
        channel_std=dm.channel_std if standardize else None,
        seed=seed,
    )
    ckpt_dir = work_dir / CHECKPOINT_DIR
    checkpoint, callbacks = _callbacks(tcfg, ckpt_dir, progress, desc or str(mcfg["name"]))
    clock = WallClock()
    callbacks.append(clock)
    last = ckpt_dir / "last.ckpt"
    _guard_checkpoints(params, store, ckpt_dir, init_state)
    trainer = _trainer(tcfg, mcfg, work_dir, callbacks, live_dir, last, progress)
    resume = last if (tcfg["resume"] and last.exists()) else None
    if resume is not None:
        log.info("resuming from %s", resume)
    trainer.fit(lit, datamodule=dm, ckpt_path=str(resume) if resume else None)
    wall = clock.total_s()
    best_epoch = _restore_best(lit, checkpoint.best_model_path or str(last))
    trainer.validate(lit, datamodule=dm, verbose=False)
    summary = dm.summary()
    lit.val_attempt_ids = np.asarray(summary["val_attempt_ids"], dtype=np.int64)  # evaluation
    metrics = {
        "model": mcfg["name"],
        "train": tcfg["name"],
        "seed": seed,
        "parameters": count_parameters(model),
        "best_epoch": best_epoch,
        "epochs": int(trainer.current_epoch),
        "global_steps": int(trainer.global_step),
        FIT_SECONDS: wall,
        **{f"val_{k}": v for k, v in lit.last_val_metrics.items()},
        **{k: v for k, v in summary.items() if k != "val_attempt_ids"},
    }
    return _clean(metrics), lit


class WallClock(Callback):
    """The fit's training seconds across resumes: the seconds of the runs before travel in
    the checkpoint, so a resumed (or resumed-when-finished) fit reports the whole
    training time, not its own few seconds."""

    def __init__(self) -> None:
        self.before_s, self._start = 0.0, None

    def on_fit_start(self, trainer: pl.Trainer, pl_module: pl.LightningModule) -> None:
        self._start = time.perf_counter()

    def total_s(self) -> float:
        running = 0.0 if self._start is None else time.perf_counter() - self._start
        return self.before_s + running

    def state_dict(self) -> dict[str, float]:
        return {"elapsed_s": self.total_s()}

    def load_state_dict(self, state_dict: dict[str, Any]) -> None:
        self.before_s = float(state_dict.get("elapsed_s", 0.0))


def _datamodule(params: dict[str, Any], store: StoreLike) -> WindowDataModule:
    """The training/validation windows of `params.train` over the store's attempts."""
    tcfg, mcfg = params["train"], params["model"]
    return WindowDataModule(
        store,
        window=int(params["data"]["window"]),
        experiment=tcfg["experiment"],
        val_fraction=float(tcfg["val_fraction"]),
        seed=int(params["seed"]),
        sampling=tcfg["sampling"],
        attempts_per_step=int(tcfg["attempts_per_step"]),
        batch_size=int(tcfg["batch_size"]),
        train_stride=_stride(tcfg, mcfg, "train_stride"),
        val_stride=_stride(tcfg, mcfg, "val_stride"),
        max_attempts=tcfg["max_attempts"],
        segment=tcfg["segment"],
    )


def _callbacks(
    tcfg: dict[str, Any], ckpt_dir: Path, progress: bool, desc: str
) -> tuple[ModelCheckpoint, list[Any]]:
    """The monitored (best) checkpoint, and every callback of the run."""
    checkpoint = ModelCheckpoint(
        dirpath=ckpt_dir,
        filename="best",
        monitor=tcfg["monitor"],
        mode=tcfg["monitor_mode"],
        enable_version_counter=False,
    )
    # A second, unmonitored checkpoint rewritten after every epoch: `save_last` of the
    # monitored one is refreshed only on a new best, so a resumed run would restart from
    # the best epoch instead of the last one (same weights in the end, hours later).
    latest = ModelCheckpoint(
        dirpath=ckpt_dir, filename="last", monitor=None, save_top_k=1, enable_version_counter=False
    )
    callbacks: list[Any] = [checkpoint, latest]
    if progress:
        callbacks.append(TQDMProgressBar(refresh_rate=10))
    else:  # `--no-progress` (dvc repro): log lines instead of a bar
        callbacks.append(EpochLog(desc, str(tcfg["monitor"])))
    if tcfg["early_stopping_patience"]:
        callbacks.append(
            EarlyStopping(
                monitor=tcfg["monitor"],
                mode=tcfg["monitor_mode"],
                patience=int(tcfg["early_stopping_patience"]),
            )
        )
    return checkpoint, callbacks


def _trainer(
    tcfg: dict[str, Any],
    mcfg: dict[str, Any],
    work_dir: Path,
    callbacks: list[Any],
    live_dir: Path | None,
    last: Path,
    progress: bool,
) -> pl.Trainer:
    """Lightning's trainer; DVCLive curves (resumed with the run) when `live_dir` is set."""
    logger: Any = False
    if live_dir is not None:
        logger = DVCLiveLogger(
            dir=str(live_dir),
            save_dvc_exp=False,
            dvcyaml=None,
            resume=last.exists(),
        )
        callbacks.append(LearningRateMonitor(logging_interval="epoch"))  # needs a logger
    return pl.Trainer(
        callbacks=callbacks,
        logger=logger,
        deterministic=bool(tcfg["deterministic"]),
        default_root_dir=str(work_dir),
        reload_dataloaders_every_n_epochs=1,
        enable_progress_bar=progress,
        enable_model_summary=False,
        num_sanity_val_steps=0,
        **_trainer_kwargs(tcfg, mcfg),
    )


def _restore_best(lit: Any, path: str) -> int:
    """Load the best checkpoint's weights into `lit`; the (1-based) epoch it was saved at."""
    state = torch.load(path, map_location="cpu", weights_only=True)
    lit.load_state_dict(state["state_dict"])
    return int(state["epoch"]) + 1  # epochs completed at the best checkpoint


#: what the training computes with (besides the network's own module): a checkpoint made
#: by other code is not resumed
_TRAINING_SOURCES = ("training/data.py", "training/module.py", "training/fit.py", "models/base.py")


def code_fingerprint(target: str | None = None) -> str:
    """SHA-256 of the sources that determine the training: data, module, fit, the model
    base class and the module of the network class `target` (`model.net._target_`), so
    that editing another model's module does not discard this model's checkpoints."""

    root = Path(preempt.__file__).parent
    files = [root / rel for rel in _TRAINING_SOURCES]
    if target and "." in target:
        spec = importlib.util.find_spec(target.rsplit(".", 1)[0])
        if spec is not None and spec.origin:
            files.append(Path(spec.origin))
    digest = hashlib.sha256()
    for f in files:
        digest.update(f.name.encode() + b"\0" + f.read_bytes())
    return digest.hexdigest()


def data_fingerprint(store: StoreLike) -> str:
    """SHA-256 of the attempts a run learns from: F/T samples, attempt bounds, outcomes,
    experiments and contact indices (a checkpoint of other data must never be resumed:
    `-S dataset=sim` would otherwise "resume" the real data's finished run)."""

    a = store.attempts
    digest = hashlib.sha256()
    for array in (
        np.ascontiguousarray(store.ft),
        np.ascontiguousarray(store.offsets, dtype=np.int64),
        a["success"].to_numpy(dtype=bool),
        a["contact_index"].to_numpy(dtype=np.int64),
    ):
        digest.update(array.tobytes())
    digest.update("\0".join(a["experiment"].astype(str)).encode())
    return digest.hexdigest()


def state_digest(state: dict[str, torch.Tensor]) -> str:
    """SHA-256 of a state dict's names and values."""
    digest = hashlib.sha256()
    for name in sorted(state):
        digest.update(name.encode() + b"\0")
        digest.update(state[name].detach().cpu().contiguous().numpy().tobytes())
    return digest.hexdigest()


def run_fingerprint(
    params: dict[str, Any], store: StoreLike, init_state: dict[str, torch.Tensor] | None = None
) -> dict[str, Any]:
    """What a checkpoint must have been trained with to be resumed: the same code, the same
    data, the same starting weights (when given) and everything but the epoch budget
    (extending `max_epochs` and resuming is legitimate)."""
    train = {k: v for k, v in params["train"].items() if k != "resume"}
    train["trainer"] = {k: v for k, v in train["trainer"].items() if k != "max_epochs"}
    wanted = {
        "model": params["model"],
        "train": train,
        "window": params["data"]["window"],
        "seed": params["seed"],
        "code": code_fingerprint(params["model"]["net"]["_target_"]),
        "data": data_fingerprint(store),
    }
    if init_state is not None:
        wanted["init"] = state_digest(init_state)
    return wanted


def _guard_checkpoints(
    params: dict[str, Any],
    store: StoreLike,
    ckpt_dir: Path,
    init_state: dict[str, torch.Tensor] | None = None,
) -> None:
    """Discard checkpoints of a run with other parameters or data, so they are never resumed."""

    stamp = ckpt_dir.with_name(ckpt_dir.name + ".json")  # beside, not in, Lightning's dir
    wanted = run_fingerprint(params, store, init_state)
    ours = [ckpt_dir / "best.ckpt", ckpt_dir / "last.ckpt"]  # all that fit writes there
    if any(p.is_file() for p in ours):
        try:
            same = json.loads(stamp.read_text()) == json.loads(json.dumps(wanted))
        except (OSError, json.JSONDecodeError):
            same = False
        if not same:
            log.warning(
                "%s: checkpoints of a run with other parameters or data; discarded", ckpt_dir
            )
            for path in ours:  # only these two files: the folder may hold someone else's
                path.unlink(missing_ok=True)
    io.write_json(stamp, wanted)


def _windows(ft: np.ndarray, starts: np.ndarray, window: int) -> np.ndarray:
    """(N, C, window) copies of the windows at `starts` (only for the strided rocket set)."""
    return ft[starts[:, None] + np.arange(window)[None, :]].transpose(0, 2, 1)


def _fit_rocket(params: dict[str, Any], store: StoreLike, model: Any) -> dict[str, Any]:
    """MiniRocket: fit on strided training windows, evaluate on strided validation windows
    (the attempts and split of `WindowDataModule`, `train.max_attempts` included)."""

    tcfg, mcfg = params["train"], params["model"]
    window, seed = int(params["data"]["window"]), int(params["seed"])
    full = limited(attempt_set(store, tcfg["experiment"], window), tcfg["max_attempts"], seed)
    tr, va = split(full, float(tcfg["val_fraction"]), seed)
    train_set, val_set = full.subset(tr), full.subset(va)
    t_stride, v_stride = _stride(tcfg, mcfg, "train_stride"), _stride(tcfg, mcfg, "val_stride")
    s_tr, o_tr = window_starts(train_set, window, t_stride)
    s_va, o_va = window_starts(val_set, window, v_stride)
    t0 = time.perf_counter()
    model.fit(_windows(train_set.ft, s_tr, window), train_set.failure[o_tr])
    p_fail = model.predict_proba(_windows(val_set.ft, s_va, window))[:, 1]
    wall = time.perf_counter() - t0
    y = val_set.failure[o_va]
    val = evaluation_metrics(y, p_fail, o_va)
    return _clean(
        {
            "model": mcfg["name"],
            "train": tcfg["name"],
            "seed": seed,
            "parameters": 0,
            FIT_SECONDS: wall,
            "val_loss": float(
                -np.mean(np.log(np.clip(np.where(y == 1, p_fail, 1 - p_fail), 1e-12, None)))
            ),
            **{f"val_{k}": v for k, v in val.items()},
            "train_attempts": len(train_set),
            "val_attempts": len(val_set),
            "train_windows_per_epoch": len(s_tr),
            "val_windows": len(s_va),
        }
    )


def export(lit: Any, params: dict[str, Any], out_dir: Path) -> list[Path]:
    """Write `model.pt` (weights + config, loadable with weights_only=True) and
    `detector.onnx` (raw windows (N, 6, window) -> [P(success), P(failure)])."""

    written: list[Path] = []
    det = lit.detector()
    model_pt = out_dir / "model.pt"
    # Through memory: saved to a path, torch names the archive's records after the file
    # (here a random temporary name), so equal weights would give different bytes.
    buffer = BytesIO()
    torch.save({"state_dict": det.state_dict(), "model": params["model"]}, buffer)
    with io.atomic_path(model_pt) as tmp:
        tmp.write_bytes(buffer.getvalue())
    written.append(model_pt)
    onnx_path = out_dir / "detector.onnx"
    window = int(params["data"]["window"])
    example = torch.zeros(1, det.model.in_channels, window)
    with io.atomic_path(onnx_path) as tmp:
        torch.onnx.export(
            det,
            (example,),
            str(tmp),
            dynamo=False,
            input_names=["ft_window"],
            output_names=["p_success_failure"],
            dynamic_axes={"ft_window": {0: "n"}, "p_success_failure": {0: "n"}},
        )
    written.append(onnx_path)
    return written
