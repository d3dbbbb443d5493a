"""Stage `crossfit NAME`: K-fold cross-fit one zoo model; the fold models and their plan.

Composes NAME's parameters as zoo_train does (`preempt.training.zoo_params`: its
conf/model config and params `zoo.budgets.NAME`) with params `zoo.crossfit.budget`
merged over them (now the CI-sized training; `{}` = the zoo's own), deals the training
attempts into params `zoo.crossfit.folds` seeded, outcome-stratified folds and trains
one model per fold without that fold (`preempt.training.crossfit`), plus one refit on
all of them (`zoo.crossfit.refit`) unless that is zoo_train@NAME's training over again
(no budget, every attempt: the plan says `refit_is_zoo_train`). Fitting only (decision
0040); writes into --out:
- fold_K/ and refit/: the models, exported as the train stage does (model.pt +
  detector.onnx, or MiniRocket's model.npz); `preempt.detect.ensemble.load_ensemble(OUT,
  K)` is the fold ensemble;
- plan.json: the attempts, each one's fold, the seed, and per fold model the sizes and
  the fit's own validation AUCs (`preempt.data.folds`).
Stage crossfit_eval@NAME scores the out-of-fold traces and the calibration from them.
Lightning's checkpoints live in --work-dir/fold_K (a rerun resumes each fold); the
seconds go to --timings.

Example:
  preempt crossfit paper_fcn --store data/store --params params.yaml \\
      --out models/crossfit/paper_fcn --work-dir models/.work/crossfit/paper_fcn \\
      --timings metrics/timings/crossfit@paper_fcn.json
"""

from __future__ import annotations

import argparse
import logging
import time
from pathlib import Path
from typing import Any

from preempt import config, io, outpaths, timings
from preempt.data import folds
from preempt.data.store import Store
from preempt.stages import add_paths
from preempt.training import crossfit
from preempt.training.zoo_params import merge, model_params

log = logging.getLogger(__name__)

OUTPUTS = {
    "--out": "export folder: fold_K/ and refit/ models, plan.json",
    "--work-dir": "Lightning checkpoints per fold, kept for resuming",
}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("name", help="zoo model (params zoo.models), e.g. paper_fcn")
    add_paths(parser, OUTPUTS)
    parser.add_argument("--timings", type=Path, help=timings.HELP)
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument("--force", action="store_true", help=io.FORCE_HELP)


def effective_params(params: dict[str, Any], name: str) -> dict[str, Any]:
    """NAME's zoo parameters with params `zoo.crossfit.budget` merged over them."""
    budget = config.section(params, "zoo", "crossfit", "budget") or {}
    unknown = set(budget) - {"model", "train"}
    if unknown:
        raise config.ConfigError(f"zoo.crossfit.budget: only model/train keys, got {unknown}")
    return merge(model_params(params, name), budget)


def export(result: crossfit.CrossFit, params: dict[str, Any], folder: Path, **fits: Any) -> None:
    """Each fold model in folder/fold_K, the refit (if any) in folder/refit, and the plan
    with the fits' summaries (and `fits`) in folder/plan.json."""
    named = [(folds.FOLD_DIR.format(f), m) for f, m in enumerate(result.fold_models)]
    if result.refit_model is not None:
        named.append((folds.REFIT_DIR, result.refit_model))
    for name, trained in named:
        (folder / name).mkdir()
        crossfit.export_model(trained, params, folder / name)
    folds.save(folder, result.plan, {"model": params["model"]["name"], **result.summary(), **fits})


def run(args: argparse.Namespace) -> int:
    params = config.load_params(args.params)
    settings = config.section(params, "zoo", "crossfit")
    eff = effective_params(params, args.name)
    outpaths.check(
        {"--timings": args.timings},
        {"--out": args.out},
        inputs=[args.store, args.params],
        force=args.force,
    )
    t0 = time.perf_counter()
    store = Store.load(args.store)
    fold_plan = crossfit.plan(
        eff, store, int(settings["folds"]), int(settings["seed"]), settings["max_attempts"]
    )
    reuse = crossfit.refit_is_the_zoo_model(settings)
    # dvc.yaml's persist output: MiniRocket writes no checkpoint, yet the folder must exist
    args.work_dir.mkdir(parents=True, exist_ok=True)
    with io.output_dirs(args.out, force=args.force):  # refused before, not after, training
        result = crossfit.cross_fit(
            eff,
            store,
            fold_plan,
            args.work_dir,
            refit=bool(settings["refit"]) and not reuse,
            progress=not args.no_progress,
        )
        with io.atomic_dir(args.out) as tmp:
            export(result, eff, tmp, refit_is_zoo_train=bool(settings["refit"]) and reuse)
    seconds = {**result.wall_s, "total": time.perf_counter() - t0}
    if args.timings is not None:
        timings.record(args.timings, f"crossfit@{args.name}", seconds)
    log.info(
        "%s: %d-fold cross-fit of %d attempts in %.0f s -> %s",
        args.name,
        fold_plan.k,
        fold_plan.attempt_ids.size,
        seconds["total"],
        args.out,
    )
    return 0
