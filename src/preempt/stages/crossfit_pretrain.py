"""Stage `crossfit_pretrain NAME`: NAME pretrained on the simulator, then cross-fitted.

Issue 17's pretraining ablation (`preempt.training.pretrain`, docs/crossfit.md): NAME's
network is first fitted on the simulated training attempts of stage collect (--sim-raw,
preprocessed in memory), with the same parameters as crossfit@NAME; its weights then
start every fold's fit of the same folds, seed and training as stage crossfit@NAME
(params `zoo.crossfit`; no refit). The out-of-fold traces are those of the same real
training attempts, so the plain cross-fit (`--base-models`, `--base-traces`) and this one
are compared paired with the paper's rule (`preempt.analysis.extra_data.compare`), as
stage crossfit_extra compares its own: on the out-of-fold traces over a bootstrap of the
attempts, and with each fold ensemble on the zoo's verification attempts over its episode
bootstrap. Writes the pretrained model (OUT/pretrain/), the fold models (OUT/fold_K/),
the out-of-fold traces (--traces) and the metrics (--metrics); Lightning's checkpoints
stay in --work-dir (pretrain/ and fold_K/, a rerun resumes).

Example:
  preempt crossfit_pretrain khanna_fcn --store data/store --sim-raw data/sim/raw \\
      --params params.yaml --base-models models_crossfit/khanna_fcn \\
      --base-traces metrics/crossfit/khanna_fcn_oof.npz \\
      --out models_crossfit_pretrain/khanna_fcn \\
      --traces metrics/crossfit_pretrain/khanna_fcn_oof.npz \\
      --metrics metrics/crossfit_pretrain/khanna_fcn.json \\
      --work-dir checkpoints/crossfit_pretrain/khanna_fcn
"""

from __future__ import annotations

import argparse
import logging
import time
from pathlib import Path
from typing import Any

import torch

from preempt import config, io
from preempt.analysis import oof
from preempt.analysis.measured import json_safe
from preempt.data.store import Store
from preempt.errors import UserError
from preempt.stages import add_paths
from preempt.stages.crossfit import effective_params
from preempt.stages.crossfit_extra import checked_plan, fit_folds, load_base, paired_metrics
from preempt.training import pretrain
from preempt.training.fit import build_model, fit

log = logging.getLogger(__name__)

OUTPUTS = {
    "--sim-raw": "stage collect's simulated attempts (the dataset's layout)",
    "--base-models": "stage crossfit@NAME's export folder (its fold ensemble)",
    "--base-traces": "stage crossfit@NAME's out-of-fold traces (.npz)",
    "--out": "export folder: pretrain/ and fold_K/ models",
    "--traces": "out-of-fold traces (.npz) to write",
    "--metrics": "metrics JSON to write",
    "--work-dir": "Lightning checkpoints (pretrain/, fold_K/), kept for resuming",
}
PRETRAIN_DIR = "pretrain"
#: the arm's name in the metrics (`preempt.analysis.extra_data.compare`)
ARM = "pretrained"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("name", help="zoo model with a torch network, e.g. khanna_fcn")
    add_paths(parser, OUTPUTS)
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument("--force", action="store_true", help=io.FORCE_HELP)


def _pretrain(args: argparse.Namespace, eff: dict[str, Any]) -> tuple[dict[str, Any], Any]:
    """Fit on the simulated attempts; (metrics with the sim store's sizes, trained)."""
    if not Path(args.sim_raw).is_dir():
        raise UserError(f"--sim-raw {args.sim_raw}: no such folder; run `dvc repro collect`")
    sim = pretrain.simulated_store(args.sim_raw, eff["data"])  # a bad file: its own report
    work = Path(args.work_dir) / PRETRAIN_DIR
    desc = f"{args.name} {PRETRAIN_DIR}"
    metrics, trained = fit(eff, sim, work, progress=not args.no_progress, desc=desc)
    success = sim.attempts["success"].to_numpy(dtype=bool)
    metrics |= {"sim_attempts": int(success.size), "sim_successes": int(success.sum())}
    return metrics, trained


def run(args: argparse.Namespace) -> int:
    params = config.load_params(args.params)
    eff = effective_params(params, args.name)
    if not isinstance(build_model(eff), torch.nn.Module):  # before any training
        raise UserError(f"crossfit_pretrain {args.name}: has no network weights to carry over")
    t0 = time.perf_counter()
    store = Store.load(args.store)
    base = load_base(args)
    plan = checked_plan(eff, store, base)
    io.check_output_files(args.traces, args.metrics)
    with io.output_dirs(args.out, force=args.force):
        pre_metrics, pre = _pretrain(args, eff)
        init = pretrain.net_state(pre)
        result = fit_folds(args, eff, store, plan, init_state=init, also={PRETRAIN_DIR: pre})
    oof.save(args.traces, result.oof)
    metrics = {
        "model": args.name,
        "folds": plan.k,
        "pretrain": {"source": str(args.sim_raw), **pre_metrics},
        **paired_metrics(args, params, store, base, result, arm=ARM),
        "wall_s": {**result.wall_s, "total": time.perf_counter() - t0},
    }
    io.write_json(args.metrics, json_safe(metrics))
    diff = metrics["verification"][f"{ARM}_minus_base"]["eq1"]
    log.info(
        "%s pretrained on %d simulated attempts: verification Eq. 1 pretrained - base %s s %s",
        args.name,
        pre_metrics["sim_attempts"],
        diff["value_s"],
        diff["ci_s"],
    )
    return 0
