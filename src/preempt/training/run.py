"""One training configuration end to end: load the store, fit, evaluate downstream, export.

What the `train` stage, each job of a Hydra sweep (`python -m preempt.stages.train -m`)
and each `zoo_train@NAME` stage run, so that all three share the data split, the seeds,
the determinism and the exported files. The metrics JSON holds `fit`'s numbers and, for
torch models, the downstream ones of `preempt.analysis.downstream` (the paper's rule and
Eq. 1 on the validation attempts, and on the held-out reactive test set).
"""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Any

import torch

from preempt import io
from preempt.analysis import downstream
from preempt.data.store import Store
from preempt.models.rocket import export_stage_outputs
from preempt.training.fit import export, fit

log = logging.getLogger(__name__)


def run_one(
    params: dict[str, Any],
    store_dir: Path,
    work_dir: Path,
    out_dir: Path | None,
    metrics_path: Path,
    live_dir: Path | None,
    progress: bool = True,
) -> dict[str, Any]:
    """Load the Store, fit, export (torch models) and write the metrics JSON."""
    store = Store.load(store_dir)
    metrics, trained = fit(params, store, work_dir, live_dir=live_dir, progress=progress)
    is_torch = isinstance(getattr(trained, "model", None), torch.nn.Module)
    if is_torch:  # the paper's rule and Eq. 1 on the validation (and test) attempts
        metrics.update(downstream.evaluate(params, store, trained, trained.val_attempt_ids))
    if out_dir is not None and is_torch:
        with io.atomic_dir(out_dir) as tmp:
            export(trained, params, tmp)
        metrics["exported"] = [str(out_dir / n) for n in ("model.pt", "detector.onnx")]
    elif out_dir is not None and hasattr(trained, "save"):  # MiniRocket: arrays, no pickle
        paths = export_stage_outputs(trained, params, metrics, out_dir, work_dir, live_dir)
        metrics["exported"] = [str(p) for p in paths]
    io.write_json(metrics_path, metrics)
    log.info(
        "%s seed %s: val window AUC %s, attempt AUC %s, Eq. 1 makespan %s s -> %s",
        metrics["model"],
        metrics["seed"],
        metrics.get("val_window_auc"),
        metrics.get("val_attempt_auc"),
        metrics.get("val_eq1_preemptive_s"),
        metrics_path,
    )
    return metrics
