"""K-fold cross-fitting: every training attempt scored by a model that never saw it.

The rule, the model and the calibration used to be chosen on the ~50 validation
attempts of one split; the other ~200 training attempts were never scored out of fit.
Cross-fitting deals the training experiment's attempts into K seeded folds stratified
by outcome (`preempt.analysis.select.cv_folds`); fold k's model is trained by the train
stage's own code (`preempt.training.fit.fit`: same split, seeds, determinism) on a
Store in which the other folds' attempts are the only `training` ones, so nothing of
fold k reaches it, not even its internal validation split or its channel
normalisation. Its traces on fold k are the out-of-fold traces
(`preempt.analysis.oof`): one per training attempt, what choosing and calibrating use.
The verification experiments are never touched here.

Deployed (on attempts no fold saw, e.g. the verification set): the fold ensemble
(`EnsembleScorer`: mean P over the K fold models) and, for comparison, one refit on all
the attempts (`refit=True`).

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

from preempt.analysis import oof
from preempt.analysis.downstream import scorer_of as torch_scorer_of
from preempt.analysis.select import Traces, cv_folds
from preempt.data.store import Store
from preempt.detect.confusion import durations, sample_times
from preempt.detect.offline import start_indices, stream_traces
from preempt.detect.rule import DecisionRule
from preempt.detect.scorer import RocketScorer, load_scorer, with_period
from preempt.training.data import attempt_set
from preempt.training.fit import export, fit

log = logging.getLogger(__name__)

#: the experiment name the attempts outside a fold's training set get in its Store view
HELD_OUT = "crossfit_held_out"
#: an export folder per fold model, and the refit's
FOLD_DIR, REFIT_DIR = "fold_{}", "refit"


@dataclass(frozen=True)
class FoldPlan:
    """The cross-fit's attempts (ascending store ids) and each one's fold."""

    attempt_ids: np.ndarray
    fold: np.ndarray
    k: int
    seed: int

    def train_ids(self, f: int) -> np.ndarray:
        """The attempts fold `f`'s model learns from (every fold but `f`)."""
        return self.attempt_ids[self.fold != f]

    def held_ids(self, f: int) -> np.ndarray:
        return self.attempt_ids[self.fold == f]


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


def held_out_traces(
    store: Store, ids: np.ndarray, scorer: Any, rule: DecisionRule, time_source: str, dt: float
) -> Traces:
    """`scorer`'s traces of attempts `ids` from the rule's start: each window's
    probabilities and decision time (`preempt.analysis.zoo.build_traces`' convention;
    not imported from there, so this module does not depend on the zoo's policies)."""
    ids = np.asarray(ids, dtype=np.int64)
    starts = start_indices(store, ids, rule)
    probs, offsets = stream_traces(store, ids, scorer, starts)
    owner = np.repeat(np.arange(ids.size), np.diff(offsets))
    last = starts[owner] + rule.window - 1 + np.arange(owner.size) - offsets[owner]
    return Traces(
        probs=probs,
        step_time_s=sample_times(store, ids[owner], last, time_source, dt),
        offsets=offsets.astype(np.int64),
        success=store.attempts.loc[ids, "success"].to_numpy(dtype=bool),
        duration_s=durations(store, ids, time_source, dt),
        attempt_ids=ids,
    )


def restricted(store: Store, train_ids: np.ndarray, experiment: str) -> Store:
    """`store` in which only `train_ids` belong to `experiment` (the others of it become
    `HELD_OUT`): what `fit` then trains and validates on. Arrays are shared, not copied."""
    attempts = store.attempts.copy()
    mine = (attempts["experiment"] == experiment).to_numpy()
    keep = np.isin(attempts.index.to_numpy(), np.asarray(train_ids, dtype=np.int64))
    attempts.loc[mine & ~keep, "experiment"] = HELD_OUT
    return dataclasses.replace(store, attempts=attempts)


def scorer_of(trained: Any, params: dict[str, Any]) -> Any:
    """A `preempt.detect` scorer of what `fit` returned, with the model's decision period."""
    period = params["model"].get("decision_period")  # optional in conf/model
    if isinstance(getattr(trained, "model", None), torch.nn.Module):
        return with_period(torch_scorer_of(trained), period)
    return with_period(RocketScorer(trained), period)


def export_model(trained: Any, params: dict[str, Any], out_dir: Path) -> list[Path]:
    """Write a fitted model as the train stage would (`model.pt` + `detector.onnx`, or
    MiniRocket's `model.npz`); `out_dir` must exist. `load_scorer(out_dir)` reads it."""
    if isinstance(getattr(trained, "model", None), torch.nn.Module):
        return export(trained, params, out_dir)
    return [trained.save(out_dir / "model.npz", extra={"model": params["model"]})]


@dataclass(eq=False)
class EnsembleScorer:
    """The fold ensemble: the mean [P(success), P(failure)] of its members (same window,
    channels and decision period, so the mean is held where each member's output is)."""

    members: list[Any]

    def __post_init__(self) -> None:
        if not self.members:
            raise ValueError("an ensemble needs at least one member")
        first = self.members[0]
        self.window, self.in_channels = int(first.window), int(first.in_channels)
        self.decision_period = int(getattr(first, "decision_period", 1))
        for m in self.members:
            same = (int(m.window), int(m.in_channels), int(getattr(m, "decision_period", 1)))
            if same != (self.window, self.in_channels, self.decision_period):
                raise ValueError("ensemble members differ in window, channels or period")

    def stream_probs(self, ft: np.ndarray) -> np.ndarray:
        return np.mean([m.stream_probs(ft) for m in self.members], axis=0)

    def window_probs(self, windows: np.ndarray) -> np.ndarray:
        return np.mean([m.window_probs(windows) for m in self.members], axis=0)


def load_ensemble(models_dir: str | Path, k: int) -> EnsembleScorer:
    """The fold ensemble from a crossfit export folder (`fold_0` .. `fold_{k-1}`)."""
    root = Path(models_dir)
    return EnsembleScorer([load_scorer(root / FOLD_DIR.format(f)) for f in range(k)])


@dataclass
class CrossFit:
    """What `cross_fit` returns: the plan, per-fold metrics, the out-of-fold traces, the
    fitted models (folds, refit) and the wall times."""

    plan: FoldPlan
    oof: oof.OutOfFold
    fold_models: list[Any]
    fold_metrics: list[dict[str, Any]]
    refit_model: Any | None
    refit_metrics: dict[str, Any] | None
    wall_s: dict[str, Any]


def _fit_on(
    params: dict[str, Any],
    store: Store,
    ids: np.ndarray,
    work_dir: Path,
    progress: bool,
    init_state: dict[str, torch.Tensor] | None = None,
) -> tuple[dict[str, Any], Any, float]:
    """(metrics, model, training seconds): `fit`'s own, which a resumed fit keeps."""
    view = restricted(store, ids, params["train"]["experiment"])
    desc = f"{params['model']['name']} {work_dir.name}"  # e.g. 'paper_fcn fold_2'
    metrics, trained = fit(
        params, view, work_dir, progress=progress, init_state=init_state, desc=desc
    )
    return metrics, trained, float(metrics["fit_wall_s"])


def cross_fit(
    params: dict[str, Any],
    store: Store,
    fold_plan: FoldPlan,
    work_dir: Path,
    refit: bool = True,
    progress: bool = False,
    init_state: dict[str, torch.Tensor] | None = None,
) -> CrossFit:
    """Train the K fold models (and the refit), score each fold with its own model; each
    fit starts from `init_state` when given (`fit`'s fine-tuning)."""
    window = int(params["data"]["window"])
    rule = DecisionRule.from_params(params["detect"], window=window)
    time_source = str(params["stats"]["time_source"])
    dt = float(params["data"]["sample_period_s"])
    models, metrics, parts = [], [], []
    wall: dict[str, Any] = {"folds_fit": [], "folds_traces": []}
    for f in range(fold_plan.k):
        m, trained, seconds = _fit_on(
            params,
            store,
            fold_plan.train_ids(f),
            work_dir / FOLD_DIR.format(f),
            progress,
            init_state,
        )
        t0 = time.perf_counter()
        scorer = scorer_of(trained, params)
        parts.append(held_out_traces(store, fold_plan.held_ids(f), scorer, rule, time_source, dt))
        wall["folds_fit"].append(seconds)
        wall["folds_traces"].append(time.perf_counter() - t0)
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
    traces = oof.concat(parts)
    order = np.argsort(traces.attempt_ids, kind="stable")
    traces = traces.subset(order)
    assert (traces.attempt_ids == fold_plan.attempt_ids).all()
    header = {"model": params["model"]["name"], "folds": fold_plan.k, "seed": fold_plan.seed}
    refit_metrics, refit_model = None, None
    if refit:
        refit_metrics, refit_model, wall["refit_fit"] = _fit_on(
            params, store, fold_plan.attempt_ids, work_dir / REFIT_DIR, progress, init_state
        )
    return CrossFit(
        plan=fold_plan,
        oof=oof.OutOfFold(traces=traces, fold=fold_plan.fold, header=header),
        fold_models=models,
        fold_metrics=metrics,
        refit_model=refit_model,
        refit_metrics=refit_metrics,
        wall_s=wall,
    )
