"""Stage `zoo_train@NAME`: train one zoo model with its budget and export it.

Composes the model's parameters (`preempt.training.zoo_params.model_params`:
conf/model/NAME.yaml, params `zoo.budgets.NAME` over the zoo's own `zoo.train`,
`data.window` and `seed`), trains it with the train stage's own code
(`preempt.training.run.run_one`: the same data split, seeds and determinism) in a
throw-away work directory (no resume), and exports it as the train stage does:
`model.pt` + `detector.onnx` (torch models) or `model.npz` (MiniRocket's fitted arrays,
no pickle), with the DVCLive curves in --live-dir. The paper FCN is trained here
(zoo_train@paper_fcn), so that the zoo does not depend on the `train` stage's
experiments; the train stage copies this fit where its own composes to the same one.
It only fits (decision 0040): the metrics JSON holds the fit's own numbers, the seconds
go to --timings, and the zoo stage evaluates the exported model.

Example:
  preempt zoo_train gru --store data/store --params params.yaml --out models/zoo_train/gru \\
      --metrics metrics/zoo_train/gru.json --live-dir metrics/zoo_train/gru_live
"""

from __future__ import annotations

import argparse
import logging
import tempfile
import time
from pathlib import Path

from preempt import config, io, timings
from preempt.stages import add_paths
from preempt.training.run import run_one
from preempt.training.zoo_params import model_params

log = logging.getLogger(__name__)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("name", help="zoo model (params zoo.models), e.g. gru")
    add_paths(
        parser, {"--out": "export folder, models/zoo_train/NAME", "--metrics": "metrics JSON"}
    )
    parser.add_argument("--live-dir", type=Path, default=None, help="DVCLive curves")
    parser.add_argument("--timings", type=Path, help=timings.HELP)
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument("--force", action="store_true", help=io.FORCE_HELP)


def run(args: argparse.Namespace) -> int:
    params = config.load_params(args.params)
    eff = model_params(params, args.name)
    eff["train"]["resume"] = False
    t0 = time.perf_counter()
    with (
        io.output_dirs(args.out, force=args.force),
        tempfile.TemporaryDirectory(prefix=f"zoo-{args.name}-") as work,
    ):
        fitted = run_one(
            eff,
            args.store,
            Path(work),
            args.out,
            args.metrics,
            live_dir=args.live_dir,
            progress=not args.no_progress,
        )
    total = time.perf_counter() - t0
    if args.timings is not None:
        seconds = {"fit": fitted.fit_s, "total": total}
        timings.record(args.timings, f"zoo_train@{args.name}", seconds)
    log.info(
        "%s trained and exported to %s in %.0f s (val window AUC %s)",
        args.name,
        args.out,
        total,
        fitted.metrics.get("val_window_auc"),
    )
    return 0
