"""Stage `train`: fit the window classifier (default: the paper's dilated FCN) on the
`training` experiment and export the detector.

Writes OUT/model.pt (weights + model config; torch.load(weights_only=True)), OUT/detector.onnx
(raw F/T windows (N, 6, 350) -> [P(success), P(failure)]), the metrics JSON (with the
downstream numbers of `preempt.analysis.downstream`: the paper's rule and Eq. 1 on the
validation attempts, and on the held-out reactive test set) and DVCLive curves
(`preempt.training.run`; params `model`, `train`, `data`, `detect`, `seed`). Lightning's
checkpoints (best and last) live in --work-dir; an interrupted run resumes from last.ckpt
when rerun. The report stage's row `fcn_parameters` is `preempt.report.train`'s.

Grids run this module as a Hydra app (one job per configuration, each in its folder):
  python -m preempt.stages.train -m model=paper_fcn,khanna_fcn seed=0,1,2 +store=data/store
  python -m preempt.stages.train -m hydra/launcher=joblib_local ...   (local parallel jobs)
and `preempt train_aggregate multirun/<date>/<time>` tabulates a sweep (mean ± SD).

Example:
  preempt train --store data/store --params params.yaml --out models \\
      --work-dir checkpoints/train --metrics metrics/train.json --live-dir metrics/train_live
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import hydra
from hydra.core.hydra_config import HydraConfig
from hydra.utils import to_absolute_path
from omegaconf import DictConfig, OmegaConf

from preempt import config, io
from preempt import log as plog
from preempt.errors import UserError
from preempt.paths import CONF_DIR
from preempt.stages import add_paths
from preempt.training.run import run_one

#: the stage's outputs (flag -> help), after --store and --params
OUTPUTS = {
    "--out": "exported model folder",
    "--work-dir": "Lightning checkpoints (best.ckpt, last.ckpt), kept for resuming",
    "--metrics": "metrics JSON to write",
    "--live-dir": "DVCLive curves",
}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_paths(parser, OUTPUTS)
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument("--force", action="store_true", help=io.FORCE_HELP)


def run(args: argparse.Namespace) -> int:
    params = config.load_params(args.params)
    with io.output_dirs(args.out, force=args.force):  # refused before, not after, training
        run_one(
            params,
            args.store,
            args.work_dir,
            args.out,
            args.metrics,
            args.live_dir,
            progress=not args.no_progress,
        )
    return 0


@hydra.main(config_path=str(CONF_DIR), config_name="config", version_base=None)
def sweep_job(cfg: DictConfig) -> float | None:
    """One job of a Hydra sweep: train `cfg` on the Store `+store=PATH` in the job's folder
    (model/, metrics.json, dvclive/); returns the validation loss for sweepers."""
    plog.setup()
    params: dict[str, Any] = OmegaConf.to_container(cfg, resolve=True)  # type: ignore[assignment]
    if "store" not in params:
        raise UserError("a sweep job trains on the Store named by +store=PATH; add it")
    store = Path(to_absolute_path(str(params.pop("store"))))
    out = Path(HydraConfig.get().runtime.output_dir)
    metrics = run_one(
        params,
        store,
        work_dir=out,
        out_dir=out / "model",
        metrics_path=out / "metrics.json",
        live_dir=out / "dvclive",
        progress=False,
    )
    value = metrics.get("val_loss")
    return float(value) if value is not None else None


if __name__ == "__main__":
    sweep_job()
