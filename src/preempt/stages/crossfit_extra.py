"""Stage `crossfit_extra NAME`: NAME's cross-fit with extra training data; the fold models.

Issue 17's extra-data ablation (`preempt.training.extra_data`, docs/crossfit.md): the
attempts of the experiment with a recorded detector (params `detect.recorded_experiment`,
the preemptive verification experiment) that it did not preempt join every fold's
training set of NAME's cross-fit: the same folds, seed and training as stage
crossfit@NAME (params `zoo.crossfit`; no refit), read from its plan (--base-models) and
checked against the store. Fitting only (decision 0040): writes the fold models and the
plan with the extra attempts (--out); stage crossfit_extra_eval@NAME scores them and
compares them with the plain cross-fit. Lightning's checkpoints stay in --work-dir, the
seconds go to --timings.

Example:
  preempt crossfit_extra khanna_fcn --store data/store --params params.yaml \\
      --base-models models/crossfit/khanna_fcn --out models/crossfit_extra/khanna_fcn \\
      --work-dir models/.work/crossfit_extra/khanna_fcn \\
      --timings metrics/timings/crossfit_extra@khanna_fcn.json
"""

from __future__ import annotations

import argparse
import dataclasses
import logging
import time
from pathlib import Path
from typing import Any

from preempt import config, io, outpaths, timings
from preempt.data import folds
from preempt.data.store import Store
from preempt.errors import UserError
from preempt.stages import add_paths
from preempt.stages.crossfit import effective_params, export
from preempt.training import crossfit, extra_data

log = logging.getLogger(__name__)

OUTPUTS = {
    "--base-models": "stage crossfit@NAME's export folder (its plan.json)",
    "--out": "export folder: fold_K/ models and plan.json",
    "--work-dir": "Lightning checkpoints per fold, kept for resuming",
}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("name", help="zoo model (params zoo.models), e.g. khanna_fcn")
    add_paths(parser, OUTPUTS)
    parser.add_argument("--timings", type=Path, help=timings.HELP)
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument("--force", action="store_true", help=io.FORCE_HELP)


def check_outputs(args: argparse.Namespace, inputs: list[Path]) -> None:
    """--out and --timings apart from the inputs (and each other), before any training."""
    outpaths.check(
        {"--timings": args.timings},
        {"--out": args.out},
        inputs=[args.store, args.params, *inputs],
        force=args.force,
    )


def checked_plan(params: dict[str, Any], store: Store, base_models: Path) -> folds.FoldPlan:
    """The plain cross-fit's folds as its plan records them, checked against the folds
    this store and these params deal (a stale base would pair other attempts)."""
    try:
        base, _fits = folds.load(base_models)
    except ValueError as err:
        raise UserError(f"--base-models: {err}") from None
    settings = config.section(params, "zoo", "crossfit")
    plain = crossfit.plan(
        params, store, int(settings["folds"]), int(settings["seed"]), settings["max_attempts"]
    )
    if not plain.same_folds(base):
        raise UserError(
            f"--base-models {base_models}: its plan deals other attempts or folds than this "
            "store and params.yaml; run `dvc repro crossfit`"
        )
    return base


def fit_folds(
    args: argparse.Namespace,
    eff: dict[str, Any],
    view: Store,
    plan: folds.FoldPlan,
    init_state: Any = None,
    also: dict[str, Any] | None = None,
    **fits: Any,
) -> crossfit.CrossFit:
    """Fit and export the fold models, their plan (with `fits`) and the models `also` (by
    folder name) into --out; the seconds to --timings."""
    args.work_dir.mkdir(parents=True, exist_ok=True)  # dvc.yaml's persist output
    t0 = time.perf_counter()
    with io.output_dirs(args.out, force=args.force):
        result = crossfit.cross_fit(
            eff,
            view,
            plan,
            args.work_dir,
            refit=False,
            progress=not args.no_progress,
            init_state=init_state,
        )
        with io.atomic_dir(args.out) as tmp:
            for folder, trained in (also or {}).items():
                (tmp / folder).mkdir()
                crossfit.export_model(trained, eff, tmp / folder)
            export(result, eff, tmp, **fits)
    if args.timings is not None:
        seconds = {**result.wall_s, "total": time.perf_counter() - t0}
        timings.record(args.timings, f"{args.command}@{args.name}", seconds)
    return result


def run(args: argparse.Namespace) -> int:
    check_outputs(args, [args.base_models])
    params = config.load_params(args.params)
    eff = effective_params(params, args.name)
    store = Store.load(args.store)
    plain = checked_plan(eff, store, args.base_models)
    source = str(config.section(params, "detect", "recorded_experiment"))
    extra = extra_data.completed_ids(store, source, int(params["data"]["window"]))
    view = extra_data.as_training(store, extra, str(eff["train"]["experiment"]))
    plan = dataclasses.replace(plain, extra_ids=extra)
    success = store.attempts.loc[extra, "success"].to_numpy(dtype=bool)
    summary = {
        "experiment": source,
        "selection": "not preempted by the experiment's recorded detector, full window",
        "attempts": int(extra.size),
        "successes": int(success.sum()),
        "failures": int((~success).sum()),
    }
    fit_folds(args, eff, view, plan, extra=summary)
    log.info("%s + %d %s attempts: fold models -> %s", args.name, extra.size, source, args.out)
    return 0
