"""One training configuration end to end: load the store, fit, export.

What the `train` stage, each job of a Hydra sweep (`python -m preempt.stages.train -m`)
and each `zoo_train@NAME` stage run, so that all three share the data split, the seeds,
the determinism and the exported files. Fitting only (decision 0040): the metrics JSON
holds `fit`'s own numbers and nothing measured with the paper's rule (the evaluation
stages read the exported weights), and never the fit's seconds, which the caller writes
to the timings record: so the file is a function of the data, the code and the params.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import torch

from preempt import io
from preempt.data.store import Store
from preempt.models.rocket import export_stage_outputs
from preempt.training.fit import FIT_SECONDS, export, fit

log = logging.getLogger(__name__)

#: a sweep job's validation attempts, beside its exported model: what an evaluation of
#: the model on the attempts it was selected on needs (`{"val_attempt_ids": [...]}`)
VAL_ATTEMPTS = "val_attempts.json"


@dataclass(frozen=True)
class Fitted:
    """What `run_one` wrote (`metrics`) and the fit's training seconds (for the timings)."""

    metrics: dict[str, Any]
    fit_s: float


def run_one(
    params: dict[str, Any],
    store_dir: Path,
    work_dir: Path,
    out_dir: Path | None,
    metrics_path: Path,
    live_dir: Path | None,
    progress: bool = True,
    val_attempts_path: Path | None = None,
) -> Fitted:
    """Load the Store, fit, export (torch models: also their validation attempt ids to
    `val_attempts_path` when given) and write the metrics JSON."""
    store = Store.load(store_dir)
    metrics, trained = fit(params, store, work_dir, live_dir=live_dir, progress=progress)
    fit_s = float(metrics.pop(FIT_SECONDS))
    is_torch = isinstance(getattr(trained, "model", None), torch.nn.Module)
    if out_dir is not None and is_torch:
        with io.atomic_dir(out_dir) as tmp:
            export(trained, params, tmp)
        metrics["exported"] = [str(out_dir / n) for n in ("model.pt", "detector.onnx")]
    elif out_dir is not None and hasattr(trained, "save"):  # MiniRocket: arrays, no pickle
        paths = export_stage_outputs(trained, params, metrics, out_dir, work_dir, live_dir)
        metrics["exported"] = [str(p) for p in paths]
    if val_attempts_path is not None and is_torch:
        ids = [int(i) for i in trained.val_attempt_ids]
        io.write_json(val_attempts_path, {"val_attempt_ids": ids})
    io.write_json(metrics_path, metrics)
    log.info(
        "%s seed %s: val window AUC %s, attempt AUC %s, fitted in %.0f s -> %s",
        metrics["model"],
        metrics["seed"],
        metrics.get("val_window_auc"),
        metrics.get("val_attempt_auc"),
        fit_s,
        metrics_path,
    )
    return Fitted(metrics, fit_s)
