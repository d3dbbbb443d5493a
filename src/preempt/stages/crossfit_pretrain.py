"""Stage `crossfit_pretrain NAME`: NAME pretrained on the simulator, then cross-fitted.

Issue 17's pretraining ablation (`preempt.training.pretrain`, docs/crossfit.md): NAME's
network is first fitted on the simulated training attempts of stage collect (--sim-raw,
preprocessed in memory), with the same parameters as crossfit@NAME; its weights then
start every fold's fit of the same folds, seed and training as stage crossfit@NAME
(params `zoo.crossfit`, its plan read from --base-models; no refit). Fitting only
(decision 0040): writes the pretrained model (OUT/pretrain/), the fold models
(OUT/fold_K/) and the plan with the pretraining's summary (OUT/plan.json); stage
crossfit_pretrain_eval@NAME scores them and compares them with the plain cross-fit.
Lightning's checkpoints stay in --work-dir (pretrain/ and fold_K/, a rerun resumes), the
seconds go to --timings.

Example:
  preempt crossfit_pretrain khanna_fcn --store data/store --sim-raw data/sim/raw \\
      --params params.yaml --base-models models/crossfit/khanna_fcn \\
      --out models/crossfit_pretrain/khanna_fcn \\
      --work-dir models/.work/crossfit_pretrain/khanna_fcn \\
      --timings metrics/timings/crossfit_pretrain@khanna_fcn.json
"""

from __future__ import annotations

import argparse
import logging
from pathlib import Path
from typing import Any

import torch

from preempt import config, io, timings
from preempt.data.store import Store
from preempt.errors import UserError
from preempt.stages import add_paths
from preempt.stages.crossfit import effective_params
from preempt.stages.crossfit_extra import check_outputs, checked_plan, fit_folds
from preempt.training import pretrain
from preempt.training.crossfit import SUMMARY_KEYS
from preempt.training.fit import build_model, fit

log = logging.getLogger(__name__)

OUTPUTS = {
    "--sim-raw": "stage collect's simulated attempts (the dataset's layout)",
    "--base-models": "stage crossfit@NAME's export folder (its plan.json)",
    "--out": "export folder: pretrain/ and fold_K/ models, plan.json",
    "--work-dir": "Lightning checkpoints (pretrain/, fold_K/), kept for resuming",
}
PRETRAIN_DIR = "pretrain"
#: what the plan keeps of the pretraining's fit (no seconds: the plan is reproducible)
PRETRAIN_KEYS = ("epochs", "best_epoch", *SUMMARY_KEYS)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("name", help="zoo model with a torch network, e.g. khanna_fcn")
    add_paths(parser, OUTPUTS)
    parser.add_argument("--timings", type=Path, help=timings.HELP)
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument("--force", action="store_true", help=io.FORCE_HELP)


def _pretrain(args: argparse.Namespace, eff: dict[str, Any]) -> tuple[dict[str, Any], Any]:
    """Fit on the simulated attempts; (its summary with the sim store's sizes, trained)."""
    if not Path(args.sim_raw).is_dir():
        raise UserError(f"--sim-raw {args.sim_raw}: no such folder; run `dvc repro collect`")
    sim = pretrain.simulated_store(args.sim_raw, eff["data"])  # a bad file: its own report
    work = Path(args.work_dir) / PRETRAIN_DIR
    desc = f"{args.name} {PRETRAIN_DIR}"
    metrics, trained = fit(eff, sim, work, progress=not args.no_progress, desc=desc)
    success = sim.attempts["success"].to_numpy(dtype=bool)
    summary = {
        "source": str(args.sim_raw),
        "sim_attempts": int(success.size),
        "sim_successes": int(success.sum()),
        **{k: metrics.get(k) for k in PRETRAIN_KEYS},
    }
    return summary, trained


def run(args: argparse.Namespace) -> int:
    check_outputs(args, [args.base_models, args.sim_raw])
    params = config.load_params(args.params)
    eff = effective_params(params, args.name)
    if not isinstance(build_model(eff), torch.nn.Module):  # before any training
        raise UserError(f"crossfit_pretrain {args.name}: has no network weights to carry over")
    store = Store.load(args.store)
    plan = checked_plan(eff, store, args.base_models)
    args.work_dir.mkdir(parents=True, exist_ok=True)  # dvc.yaml's persist output
    summary, pre = _pretrain(args, eff)
    init = pretrain.net_state(pre)
    fit_folds(args, eff, store, plan, init_state=init, also={PRETRAIN_DIR: pre}, pretrain=summary)
    log.info(
        "%s pretrained on %d simulated attempts: fold models -> %s",
        args.name,
        summary["sim_attempts"],
        args.out,
    )
    return 0
