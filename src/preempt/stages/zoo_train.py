"""Stage `zoo_train@NAME`: train one zoo model with its budget and export it.

Composes the model's parameters (`preempt.training.zoo_params.model_params`:
conf/model/NAME.yaml, params `zoo.budgets.NAME` over the zoo's own `zoo.train`,
`data.window` and `seed`), trains it with the train stage's own code
(`preempt.training.run.run_one`: the same data split, seeds and determinism) in a
throw-away work directory (no resume), and exports it as the train stage does:
`model.pt` + `detector.onnx` (torch models) or `model.npz` (MiniRocket's fitted arrays,
no pickle), with the DVCLive curves in --live-dir. The zoo follows its own params, not
the `train` stage's experiments; but where the train stage's fit (--train-dir,
--train-metrics, --train-live) composes to this one, it is copied, not repeated
(`preempt.training.reuse`, decision 0044: zoo_train@paper_fcn at the paper's settings),
and the log names the first setting that differs otherwise. It only fits (decision
0040): the metrics JSON holds the fit's own numbers, the seconds go to --timings, and
the zoo stage evaluates the exported model.

Example:
  preempt zoo_train gru --store data/store --params params.yaml --out models/zoo_train/gru \\
      --metrics metrics/zoo_train/gru.json --live-dir metrics/zoo_train/gru_live
  preempt zoo_train paper_fcn ... --train-dir models/train --train-metrics metrics/train.json \\
      --train-live metrics/train_live
"""

from __future__ import annotations

import argparse
import logging
import tempfile
import time
from pathlib import Path
from typing import Any

from preempt import config, io, timings
from preempt.errors import UserError
from preempt.stages import add_paths
from preempt.training import reuse
from preempt.training.run import Fitted, run_one
from preempt.training.zoo_params import model_params

log = logging.getLogger(__name__)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("name", help="zoo model (params zoo.models), e.g. gru")
    add_paths(
        parser, {"--out": "export folder, models/zoo_train/NAME", "--metrics": "metrics JSON"}
    )
    parser.add_argument("--live-dir", type=Path, default=None, help="DVCLive curves")
    twin = parser.add_argument_group("the train stage's fit, copied where it is this one")
    twin.add_argument("--train-dir", type=Path, default=None, help="its export, models/train")
    twin.add_argument("--train-metrics", type=Path, default=None, help="its metrics JSON")
    twin.add_argument("--train-live", type=Path, default=None, help="its DVCLive curves")
    parser.add_argument("--timings", type=Path, help=timings.HELP)
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument("--force", action="store_true", help=io.FORCE_HELP)


def _copied(params: dict[str, Any], eff: dict[str, Any], args: argparse.Namespace) -> bool:
    """Copy the train stage's fit when it is this training; False: fit here."""
    if args.train_dir is None:
        return False
    if args.train_metrics is None:
        raise UserError("--train-dir needs --train-metrics (the train stage's metrics JSON)")
    why = reuse.train_difference(params, args.name)
    if why is not None:
        log.info("zoo_train@%s: fitting here, not copying the train stage's fit (%s)",
                 args.name, why)  # fmt: skip
        return False
    live = args.train_live if args.live_dir is not None else None
    reuse.copy_train_fit(
        eff, args.train_dir, args.train_metrics, live, args.out, args.metrics, args.live_dir
    )
    log.info("zoo_train@%s is the train stage's fit: copied to %s", args.name, args.out)
    return True


def _fit(eff: dict[str, Any], args: argparse.Namespace) -> Fitted:
    """Train in a throw-away work directory (no resume) and export."""
    with tempfile.TemporaryDirectory(prefix=f"zoo-{args.name}-") as work:
        fitted = run_one(
            eff,
            args.store,
            Path(work),
            args.out,
            args.metrics,
            live_dir=args.live_dir,
            progress=not args.no_progress,
        )
    log.info("%s trained and exported to %s (val window AUC %s)",
             args.name, args.out, fitted.metrics.get("val_window_auc"))  # fmt: skip
    return fitted


def run(args: argparse.Namespace) -> int:
    params = config.load_params(args.params)
    eff = model_params(params, args.name)
    eff["train"]["resume"] = False
    t0 = time.perf_counter()
    with io.output_dirs(args.out, force=args.force):  # refused before, not after, fitting
        seconds = {"copied": 1.0} if _copied(params, eff, args) else {"fit": _fit(eff, args).fit_s}
    if args.timings is not None:
        seconds["total"] = time.perf_counter() - t0
        timings.record(args.timings, f"zoo_train@{args.name}", seconds)
    return 0
