"""Stage `train`: fit the window classifier (default: the paper's dilated FCN) on the
`training` experiment and export the detector.

Writes OUT/model.pt (weights + model config; torch.load(weights_only=True)), OUT/detector.onnx
(raw F/T windows (N, 6, 350) -> [P(success), P(failure)]), the metrics JSON (the fit's
own numbers: epochs, best epoch, validation loss, accuracies and AUCs) and DVCLive curves
(`preempt.training.run`; params `model`, `train`, `data.window`, `seed`). It only fits
(decision 0040): what the paper's rule makes of the model is stage `detect`'s, and the
fit's seconds go to --timings. Lightning's checkpoints (best and last) live in
--work-dir; an interrupted run resumes from last.ckpt when rerun. The report stage's row
`fcn_parameters` is `preempt.report.train`'s.

Stage zoo_train@`model.name` copies this fit where the zoo's training of that model
composes to the same one (`preempt.training.reuse`, decision 0044), so the paper FCN is
trained once and an experiment on this stage never waits for the zoo.

Grids run this module as a Hydra app (one job per configuration, each in its folder:
model/, metrics.json, val_attempts.json, dvclive/):
  python -m preempt.stages.train -m model=paper_fcn,khanna_fcn seed=0,1,2 +store=data/store
  python -m preempt.stages.train -m hydra/launcher=joblib_local ...   (local parallel jobs)
  ... +timings=DIR   (each job's wall times as DIR/<job number>.json)
and `preempt train_aggregate multirun/<date>/<time>` tabulates a sweep (mean ± SD).

Example:
  preempt train --store data/store --params params.yaml --out models/train \\
      --work-dir models/.work/train --metrics metrics/train.json \\
      --live-dir metrics/train_live
"""

from __future__ import annotations

import argparse
import logging
from pathlib import Path
from typing import Any

import hydra
from hydra.core.hydra_config import HydraConfig
from hydra.utils import to_absolute_path
from omegaconf import DictConfig, OmegaConf

from preempt import config, io, timings
from preempt import log as plog
from preempt.errors import UserError
from preempt.paths import CONF_DIR
from preempt.stages import add_paths
from preempt.training.run import VAL_ATTEMPTS, run_one

log = logging.getLogger(__name__)

#: the stage's outputs (flag -> help), after --store and --params
OUTPUTS = {
    "--out": "exported model folder",
    "--work-dir": "Lightning checkpoints (best.ckpt, last.ckpt), kept for resuming",
    "--metrics": "metrics JSON to write",
    "--live-dir": "DVCLive curves",
}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_paths(parser, OUTPUTS)
    parser.add_argument("--timings", type=Path, help=timings.HELP)
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument("--force", action="store_true", help=io.FORCE_HELP)


def run(args: argparse.Namespace) -> int:
    params = config.load_params(args.params)
    with io.output_dirs(args.out, force=args.force):  # refused before, not after, training
        fitted = run_one(
            params,
            args.store,
            args.work_dir,
            args.out,
            args.metrics,
            args.live_dir,
            progress=not args.no_progress,
        )
    if args.timings is not None:
        timings.record(args.timings, "train", {"total": fitted.fit_s})
    return 0


@hydra.main(config_path=str(CONF_DIR), config_name="config", version_base=None)
def sweep_job(cfg: DictConfig) -> float | None:
    """One job of a Hydra sweep: train `cfg` on the Store `+store=PATH` in the job's folder
    (model/, metrics.json, val_attempts.json, dvclive/), its wall times to
    `+timings=DIR`/<job number>.json when given; returns the validation loss for sweepers."""
    plog.setup()
    params: dict[str, Any] = OmegaConf.to_container(cfg, resolve=True)  # type: ignore[assignment]
    if "store" not in params:
        raise UserError("a sweep job trains on the Store named by +store=PATH; add it")
    store = Path(to_absolute_path(str(params.pop("store"))))
    record = params.pop("timings", None)  # optional: a sweep by hand need not time itself
    hydra_cfg = HydraConfig.get()
    out = Path(hydra_cfg.runtime.output_dir)
    fitted = run_one(
        params,
        store,
        work_dir=out,
        out_dir=out / "model",
        metrics_path=out / "metrics.json",
        live_dir=out / "dvclive",
        progress=False,
        val_attempts_path=out / VAL_ATTEMPTS,
    )
    if record is not None:
        path = Path(to_absolute_path(str(record))) / f"{hydra_cfg.job.num}.json"
        timings.record(path, "train", {"total": fitted.fit_s})
    value = fitted.metrics.get("val_loss")
    return float(value) if value is not None else None


if __name__ == "__main__":
    sweep_job()
