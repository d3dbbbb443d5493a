"""Stage `zoo_train@NAME`: train one zoo model with its budget and export it.

`preempt zoo-train NAME --out models_zoo/NAME` composes the model's parameters
(`preempt.zoo.params.model_params`: conf/model/NAME.yaml, params `zoo.budgets.NAME`,
this run's `train`, `data.window` and `seed`), trains it with the train stage's own
code (`preempt.train.run_one`: the same data split, seeds and determinism) in a
throw-away work directory (no resume: each budget is minutes), and exports it as the
train stage does: `model.pt` + `detector.onnx` (torch models) or `model.npz`
(MiniRocket's fitted arrays, no pickle). The paper FCN is not trained here: the zoo
takes it from the `train` stage (params `zoo.from_train_stage`).
"""

from __future__ import annotations

import argparse
import logging
import tempfile
import time
from pathlib import Path

from preempt import io
from preempt.paths import PARAMS_FILE, STORE_DIR

log = logging.getLogger(__name__)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("name", help="zoo model (params zoo.models), e.g. gru")
    parser.add_argument("--store", type=Path, default=STORE_DIR, help="the Store (data/store)")
    parser.add_argument("--out", type=Path, required=True, help="export dir, models_zoo/NAME")
    parser.add_argument("--metrics", type=Path, required=True, help="training metrics JSON")
    parser.add_argument("--params", type=Path, default=PARAMS_FILE, help="params.yaml")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument("--force", action="store_true", help=io.FORCE_HELP)


def run(args: argparse.Namespace) -> int:
    from preempt import config
    from preempt.train import run_one
    from preempt.zoo.params import model_params

    params = config.load_params(args.params)
    zoo = config.section(params, "zoo")
    if args.name == zoo.get("from_train_stage"):
        raise SystemExit(f"{args.name} comes from the train stage (zoo.from_train_stage)")
    eff = model_params(params, args.name)
    eff["train"]["resume"] = False
    t0 = time.perf_counter()
    with (
        io.output_dirs(args.out, force=args.force),
        tempfile.TemporaryDirectory(prefix=f"zoo-{args.name}-") as work,
    ):
        metrics = run_one(
            eff,
            args.store,
            Path(work),
            args.out,
            args.metrics,
            live_dir=None,
            progress=not args.no_progress,
        )
    log.info(
        "%s trained and exported to %s in %.0f s (val window AUC %s)",
        args.name,
        args.out,
        time.perf_counter() - t0,
        metrics.get("val_window_auc"),
    )
    return 0
