"""K-fold cross-fitting: K models, each trained without one fold of the training attempts.

The rule, the model and the calibration used to be chosen on the ~50 validation
attempts of one split; the other ~200 training attempts were never scored out of fit.
Cross-fitting deals the training experiment's attempts into K seeded folds stratified
by outcome (`preempt.data.index.cv_folds`); fold k's model is trained by the train
stage's own code (`preempt.training.fit.fit`: same split, seeds, determinism) on a
Store in which the other folds' attempts are the only `training` ones, so nothing of
fold k reaches it, not even its internal validation split or its channel
normalisation. This module only fits (decision 0040): the plan (`preempt.data.folds`)
is written beside the exported fold models, and stage `crossfit_eval` scores each fold
with its own model (the out-of-fold traces). The verification experiments are never
touched here.

Deployed (on attempts no fold saw, e.g. the verification set): the fold ensemble
(`preempt.detect.ensemble`) and, for comparison, one refit on all the attempts
(`refit=True`).

The attempts: those of `train.experiment` with a full window after contact (as the
training takes them), optionally a seeded outcome-balanced subset of `max_attempts`
(CI-sized runs); `train.max_attempts` (train=ci) then shrinks each fold's training set
further, which leaves the out-of-fold traces complete.
"""

from __future__ import annotations

import dataclasses
import logging
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch

from preempt.data.folds import FOLD_DIR, REFIT_DIR, FoldPlan
from preempt.data.index import cv_folds
from preempt.data.store import Store
from preempt.training.data import attempt_set
from preempt.training.fit import export, fit

log = logging.getLogger(__name__)

#: the experiment name the attempts outside a fold's training set get in its Store view
HELD_OUT = "crossfit_held_out"
#: what the plan keeps of each fit's metrics (no seconds: the plan is reproducible)
SUMMARY_KEYS = ("train_attempts", "val_attempts", "val_window_auc", "val_attempt_auc")


def plan(params: dict[str, Any], store: Any, k: int, seed: int, limit: int | None) -> FoldPlan:
    """K seeded, outcome-stratified folds over the training attempts (module docstring)."""
    full = attempt_set(store, params["train"]["experiment"], int(params["data"]["window"]))
    ids = np.sort(full.attempt_ids)
    success = store.attempts.loc[ids, "success"].to_numpy(dtype=bool)
    if limit is not None and limit < ids.size:  # half successes, half failures, seeded
        rng = np.random.default_rng(seed)
        quota = {True: limit // 2, False: limit - limit // 2}
        ids = np.sort(
            np.concatenate([rng.permutation(ids[success == s])[: quota[s]] for s in quota])
        )
        success = store.attempts.loc[ids, "success"].to_numpy(dtype=bool)
    return FoldPlan(attempt_ids=ids, fold=cv_folds(success, k, seed), k=k, seed=seed)


def refit_is_the_zoo_model(settings: dict[str, Any]) -> bool:
    """Whether the refit would repeat zoo_train@NAME's training: with no budget over the
    zoo's parameters and every training attempt, it has the same parameters, attempts,
    validation split and seeds, so the same weights (docs/crossfit.md). It is then not
    trained again; the zoo deploys zoo_train@NAME's model as NAME@refit."""
    return not (settings.get("budget") or {}) and settings.get("max_attempts") is None


def restricted(store: Store, train_ids: np.ndarray, experiment: str) -> Store:
    """`store` in which only `train_ids` belong to `experiment` (the others of it become
    `HELD_OUT`): what `fit` then trains and validates on. Arrays are shared, not copied."""
    attempts = store.attempts.copy()
    mine = (attempts["experiment"] == experiment).to_numpy()
    keep = np.isin(attempts.index.to_numpy(), np.asarray(train_ids, dtype=np.int64))
    attempts.loc[mine & ~keep, "experiment"] = HELD_OUT
    return dataclasses.replace(store, attempts=attempts)


def export_model(trained: Any, params: dict[str, Any], out_dir: Path) -> list[Path]:
    """Write a fitted model as the train stage would (`model.pt` + `detector.onnx`, or
    MiniRocket's `model.npz`); `out_dir` must exist. `load_scorer(out_dir)` reads it."""
    if isinstance(getattr(trained, "model", None), torch.nn.Module):
        return export(trained, params, out_dir)
    return [trained.save(out_dir / "model.npz", extra={"model": params["model"]})]


@dataclass
class CrossFit:
    """What `cross_fit` returns: the plan, the fitted models (folds, refit), what the
    fitting knows of each (`summary`) and the seconds (for the timings record only)."""

    plan: FoldPlan
    fold_models: list[Any]
    fold_metrics: list[dict[str, Any]]
    refit_model: Any | None
    refit_metrics: dict[str, Any] | None
    wall_s: dict[str, Any]

    def summary(self) -> dict[str, Any]:
        """Per fold and for the refit: sizes and the fit's own validation AUCs."""
        folds = [
            {"held_out_attempts": int(self.plan.held_ids(f).size), **_kept(m)}
            for f, m in enumerate(self.fold_metrics)
        ]
        refit = None if self.refit_metrics is None else _kept(self.refit_metrics)
        return {"fold_fits": folds, "refit": refit}


def _kept(metrics: dict[str, Any]) -> dict[str, Any]:
    return {k: metrics.get(k) for k in SUMMARY_KEYS}


def _fit_on(
    params: dict[str, Any],
    store: Store,
    ids: np.ndarray,
    work_dir: Path,
    progress: bool,
    init_state: dict[str, torch.Tensor] | None = None,
) -> tuple[dict[str, Any], Any, float]:
    """(metrics, model, seconds of this run)."""
    view = restricted(store, ids, params["train"]["experiment"])
    desc = f"{params['model']['name']} {work_dir.name}"  # e.g. 'paper_fcn fold_2'
    t0 = time.perf_counter()
    metrics, trained = fit(
        params, view, work_dir, progress=progress, init_state=init_state, desc=desc
    )
    return metrics, trained, time.perf_counter() - t0


def cross_fit(
    params: dict[str, Any],
    store: Store,
    fold_plan: FoldPlan,
    work_dir: Path,
    refit: bool = True,
    progress: bool = False,
    init_state: dict[str, torch.Tensor] | None = None,
) -> CrossFit:
    """Train the K fold models (and the refit); each fit starts from `init_state` when
    given (`fit`'s fine-tuning)."""
    models, metrics = [], []
    wall: dict[str, Any] = {"folds_fit": []}
    for f in range(fold_plan.k):
        m, trained, seconds = _fit_on(
            params,
            store,
            fold_plan.train_ids(f),
            work_dir / FOLD_DIR.format(f),
            progress,
            init_state,
        )
        wall["folds_fit"].append(seconds)
        models.append(trained)
        metrics.append(m)
        log.info(
            "fold %d/%d: %d attempts held out, fit %.1f s, val window AUC %s",
            f + 1,
            fold_plan.k,
            fold_plan.held_ids(f).size,
            seconds,
            m.get("val_window_auc"),
        )
    refit_metrics, refit_model = None, None
    if refit:
        refit_metrics, refit_model, wall["refit_fit"] = _fit_on(
            params, store, fold_plan.attempt_ids, work_dir / REFIT_DIR, progress, init_state
        )
    return CrossFit(
        plan=fold_plan,
        fold_models=models,
        fold_metrics=metrics,
        refit_model=refit_model,
        refit_metrics=refit_metrics,
        wall_s=wall,
    )
