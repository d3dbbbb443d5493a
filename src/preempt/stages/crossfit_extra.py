"""Stage `crossfit_extra NAME`: NAME's cross-fit with extra training data, against the plain one.

Issue 17's extra-data ablation (`preempt.training.extra_data`, docs/crossfit.md): the
attempts of the experiment with a recorded detector (params `detect.recorded_experiment`,
the preemptive verification experiment) that it did not preempt join every fold's
training set of NAME's cross-fit (the same folds, seed and training as stage
crossfit@NAME, params `zoo.crossfit`; no refit). The out-of-fold traces are those of the
same training attempts, so the plain cross-fit (`--base-models`, `--base-traces`) and
this one are compared paired with the paper's rule (`preempt.analysis.extra_data`): on
the out-of-fold traces over a bootstrap of the attempts, and with each fold ensemble on
the zoo's verification attempts over its episode bootstrap
(`zoo.policies.bootstrap`). Writes the fold models (--out), the out-of-fold traces
(--traces) and the metrics (--metrics); Lightning's checkpoints stay in --work-dir.

Example:
  preempt crossfit_extra khanna_fcn --store data/store --params params.yaml \\
      --base-models models_crossfit/khanna_fcn \\
      --base-traces metrics/crossfit/khanna_fcn_oof.npz \\
      --out models_crossfit_extra/khanna_fcn \\
      --traces metrics/crossfit_extra/khanna_fcn_oof.npz \\
      --metrics metrics/crossfit_extra/khanna_fcn.json \\
      --work-dir checkpoints/crossfit_extra/khanna_fcn
"""

from __future__ import annotations

import argparse
import logging
import time
from typing import Any

import numpy as np

from preempt import config, io
from preempt.analysis import extra_data as compare
from preempt.analysis import intervals, oof
from preempt.analysis.measured import json_safe
from preempt.analysis.zoo import verification_ids
from preempt.data.episodes import group_episodes
from preempt.data.store import Store
from preempt.detect.rule import DecisionRule
from preempt.errors import UserError
from preempt.stages import add_paths
from preempt.stages.crossfit import effective_params, oof_metrics
from preempt.training import crossfit, extra_data

log = logging.getLogger(__name__)

OUTPUTS = {
    "--base-models": "stage crossfit@NAME's export folder (its fold ensemble)",
    "--base-traces": "stage crossfit@NAME's out-of-fold traces (.npz)",
    "--out": "export folder: fold_K/ models",
    "--traces": "out-of-fold traces (.npz) to write",
    "--metrics": "metrics JSON to write",
    "--work-dir": "Lightning checkpoints per fold, kept for resuming",
}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("name", help="zoo model (params zoo.models), e.g. khanna_fcn")
    add_paths(parser, OUTPUTS)
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument("--force", action="store_true", help=io.FORCE_HELP)


def checked_plan(params: dict[str, Any], store: Store, base: oof.OutOfFold) -> Any:
    """The plain cross-fit's folds, checked against its out-of-fold traces."""
    settings = config.section(params, "zoo", "crossfit")
    folds, seed = int(settings["folds"]), int(settings["seed"])
    plain = crossfit.plan(params, store, folds, seed, settings["max_attempts"])
    if not np.array_equal(plain.attempt_ids, base.traces.attempt_ids):
        raise UserError(
            "--base-traces: not scored on this cross-fit's attempts; run `dvc repro crossfit`"
        )
    return plain


def _weights(params: dict[str, Any], store: Store, n_train: int, ver_ids: np.ndarray) -> Any:
    """(training, verification) bootstrap multiplicities, as the zoo draws them."""
    boot = config.section(params, "zoo", "policies", "bootstrap")
    b = int(boot["replicates"])
    time_source = str(config.section(params, "stats", "time_source"))
    dt = float(config.section(params, "data", "sample_period_s"))
    experiment = str(config.section(params, "detect", "experiment"))
    episode = group_episodes(store.select(experiment), time_source, dt).attempt_episode
    sel_seed = int(config.section(params, "zoo", "selection", "seed"))
    return (
        intervals.weights(np.arange(n_train), b, int(params["seed"])),
        intervals.weights(episode.loc[ver_ids].to_numpy(), b, sel_seed),
    )


def _verification(params: dict[str, Any], store: Store, scorers: list[Any]) -> list[Any]:
    """Each scorer's traces of the zoo's verification attempts (`zoo.max_attempts` of the
    reactive ones for CI-sized runs, all of them otherwise), from the rule's start."""
    rule = DecisionRule.from_params(params["detect"], window=int(params["data"]["window"]))
    ids = verification_ids(store, params)
    time_source = str(params["stats"]["time_source"])
    dt = float(params["data"]["sample_period_s"])
    return [crossfit.held_out_traces(store, ids, s, rule, time_source, dt) for s in scorers]


def load_base(args: argparse.Namespace) -> oof.OutOfFold:
    """Stage crossfit@NAME's out-of-fold traces (--base-traces)."""
    try:
        return oof.load(args.base_traces)
    except (OSError, ValueError) as err:
        raise UserError(f"{err}; run `dvc repro crossfit@{args.name}`") from err


def paired_metrics(
    args: argparse.Namespace,
    params: dict[str, Any],
    store: Store,
    base: oof.OutOfFold,
    result: Any,
    arm: str = "extra",
) -> dict[str, Any]:
    """Out-of-fold AUCs and the paired comparison (`arm` − base) with the paper's rule: on
    the out-of-fold traces, and with both fold ensembles on the verification attempts."""
    eff = effective_params(params, args.name)
    ensembles = [
        crossfit.load_ensemble(args.base_models, int(base.header["folds"])),
        crossfit.EnsembleScorer([crossfit.scorer_of(m, eff) for m in result.fold_models]),
    ]
    ver = _verification(params, store, ensembles)
    rule = DecisionRule.from_params(params["detect"], window=int(params["data"]["window"]))
    conf = float(config.section(params, "zoo", "policies", "bootstrap", "confidence"))
    w = _weights(params, store, base.traces.n, ver[0].attempt_ids)
    train, verification = (base.traces, result.oof.traces), (ver[0], ver[1])
    return {
        "oof": {"base": oof_metrics(base.traces), arm: oof_metrics(result.oof.traces)},
        **compare.compare(train, verification, rule, w, conf, arm=arm),
    }


def fit_folds(
    args: argparse.Namespace,
    eff: dict[str, Any],
    view: Store,
    plan: Any,
    init_state: Any = None,
    also: dict[str, Any] | None = None,
) -> Any:
    """Fit and export the fold models into --out (and the models `also`, by folder name);
    call it inside `io.output_dirs(args.out)`."""
    args.work_dir.mkdir(parents=True, exist_ok=True)  # dvc.yaml's persist output
    result = crossfit.cross_fit(
        eff,
        view,
        plan,
        args.work_dir,
        refit=False,
        progress=not args.no_progress,
        init_state=init_state,
    )
    named = {crossfit.FOLD_DIR.format(f): m for f, m in enumerate(result.fold_models)}
    with io.atomic_dir(args.out) as tmp:
        for folder, trained in {**(also or {}), **named}.items():
            (tmp / folder).mkdir()
            crossfit.export_model(trained, eff, tmp / folder)
    return result


def run(args: argparse.Namespace) -> int:
    params = config.load_params(args.params)
    eff = effective_params(params, args.name)
    t0 = time.perf_counter()
    store = Store.load(args.store)
    base = load_base(args)
    source = str(config.section(params, "detect", "recorded_experiment"))
    extra = extra_data.completed_ids(store, source, int(params["data"]["window"]))
    view = extra_data.as_training(store, extra, str(eff["train"]["experiment"]))
    plain = checked_plan(eff, store, base)
    plan = extra_data.ExtraFoldPlan(plain.attempt_ids, plain.fold, plain.k, plain.seed, extra)
    io.check_output_files(args.traces, args.metrics)
    with io.output_dirs(args.out, force=args.force):
        result = fit_folds(args, eff, view, plan)
    oof.save(args.traces, result.oof)
    success = store.attempts.loc[extra, "success"].to_numpy(dtype=bool)
    metrics = {
        "model": args.name,
        "folds": plan.k,
        "extra": {
            "experiment": source,
            "selection": "not preempted by the experiment's recorded detector, full window",
            "attempts": int(extra.size),
            "successes": int(success.sum()),
            "failures": int((~success).sum()),
        },
        **paired_metrics(args, params, store, base, result),
        "wall_s": {**result.wall_s, "total": time.perf_counter() - t0},
    }
    io.write_json(args.metrics, json_safe(metrics))
    diff = metrics["verification"]["extra_minus_base"]["eq1"]
    log.info(
        "%s + %d %s attempts: verification Eq. 1 extra - base %s s %s (%.0f s)",
        args.name,
        extra.size,
        source,
        diff["value_s"],
        diff["ci_s"],
        metrics["wall_s"]["total"],
    )
    return 0
