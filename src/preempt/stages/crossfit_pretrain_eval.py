"""Stage `crossfit_pretrain_eval NAME`: the pretrained cross-fit against the plain one.

Scores the out-of-fold traces of stage crossfit_pretrain@NAME's fold models (--models)
and compares the two cross-fits paired with the paper's rule, as stage
crossfit_extra_eval compares its arm (`preempt.stages.crossfit_extra_eval.paired`): on
the out-of-fold traces over a bootstrap of the attempts, and with each fold ensemble on
the zoo's verification attempts over its episode bootstrap. Writes the arm's
out-of-fold traces (--traces) and the metrics (--metrics), with the pretraining's
summary from the arm's plan. An evaluation stage (decision 0040).

Example:
  preempt crossfit_pretrain_eval khanna_fcn --store data/store --params params.yaml \\
      --base-models models/crossfit/khanna_fcn \\
      --base-traces metrics/crossfit/khanna_fcn_oof.npz \\
      --models models/crossfit_pretrain/khanna_fcn \\
      --traces metrics/crossfit_pretrain/khanna_fcn_oof.npz \\
      --metrics metrics/crossfit_pretrain/khanna_fcn.json
"""

from __future__ import annotations

import argparse
import logging

from preempt import io
from preempt.stages import add_paths
from preempt.stages.crossfit_extra_eval import OUTPUTS, paired

log = logging.getLogger(__name__)

#: the arm's name in the metrics (`preempt.analysis.extra_data.compare`)
ARM = "pretrained"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("name", help="zoo model with a torch network, e.g. khanna_fcn")
    add_paths(parser, OUTPUTS)


def run(args: argparse.Namespace) -> int:
    fits, comparison = paired(args, f"crossfit_pretrain@{args.name}", ARM)
    metrics = {"model": args.name, "folds": fits["folds"], "pretrain": fits["pretrain"]}
    io.write_json(args.metrics, io.json_safe({**metrics, **comparison}))
    diff = comparison["verification"][f"{ARM}_minus_base"]["eq1"]
    log.info(
        "%s pretrained on %d simulated attempts: verification Eq. 1 pretrained - base %s s %s",
        args.name,
        fits["pretrain"]["sim_attempts"],
        diff["value_s"],
        diff["ci_s"],
    )
    return 0
