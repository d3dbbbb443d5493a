"""Stage `ablation_eval`: the training ablation's table and paired comparisons, from the
weights the `ablation` stage's jobs exported.

For each job of the sweep in --runs it loads the exported model (job/model/,
`preempt.detect.scorer.load_scorer`) and runs the paper's rule (params `detect`) on the
job's validation attempts (job/val_attempts.json) and on the held-out reactive
experiment (`preempt.analysis.downstream`: confusion, Eq. 1 beside Eq. 9), beside the
job's fit numbers (job/metrics.json). `preempt.training.aggregate` tabulates the jobs
into --out (summary.{csv,json,md}: mean ± SD over seeds), and each `ablation.compare`
entry is a paired comparison of two arms by seed (`preempt.analysis.ablation`), written
to comparison.json; the report stage's rows `ablation_<id>_*` are
`preempt.report.ablation`'s. Seconds of scoring, never of training: a re-run after an
edit of the rule or Eq. 1 costs seconds, not the sweep.

Example:
  preempt ablation_eval --store data/store --params params.yaml --runs models/ablation \\
      --out metrics/ablation
"""

from __future__ import annotations

import argparse
import logging
from pathlib import Path
from typing import Any

import numpy as np

from preempt import config, io, outpaths, readers
from preempt.analysis import downstream
from preempt.analysis.ablation import compare
from preempt.data.store import Store
from preempt.detect.scorer import load_scorer
from preempt.errors import UserError
from preempt.stages import add_paths
from preempt.stages._inputs import load_store
from preempt.training.aggregate import load_jobs, write_summary
from preempt.training.run import VAL_ATTEMPTS

log = logging.getLogger(__name__)

#: the files written into --out
OUT_FILES = ("summary.csv", "summary.json", "summary.md", "comparison.json")
#: a job's export folder in its Hydra job folder (`preempt.stages.train.sweep_job`)
MODEL_DIR = "model"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_paths(
        parser,
        {
            "--runs": "the ablation's Hydra sweep folder (stage ablation)",
            "--out": "folder of summary.* and comparison.json",
        },
    )


def val_attempt_ids(job: Path, store: Store) -> np.ndarray:
    """The attempts `job` was selected on, as its fit recorded them; refused (one line
    naming the file) unless a list of the store's attempt ids."""
    path = job / VAL_ATTEMPTS
    what = "a sweep job's validation attempts (python -m preempt.stages.train -m)"
    ids = readers.load_json_object(path, what).get("val_attempt_ids")
    n = len(store.attempts)
    if not isinstance(ids, list) or not all(
        isinstance(i, int) and not isinstance(i, bool) and 0 <= i < n for i in ids
    ):
        raise UserError(
            f"{path}: 'val_attempt_ids' must be a list of attempt ids in [0, {n}); "
            "rerun `dvc repro ablation`"
        )
    return np.asarray(ids, dtype=np.int64)


def job_metrics(params: dict[str, Any], store: Store, job: Path) -> dict[str, Any]:
    """The paper's rule and Eq. 1 of `job`'s exported model (`downstream.evaluate`)."""
    scorer = load_scorer(job / MODEL_DIR)
    return downstream.evaluate(params, store, scorer, val_attempt_ids(job, store))


def run(args: argparse.Namespace) -> int:
    params = config.load_params(args.params)
    ablation = config.section(params, "ablation")
    outpaths.check(
        {f"--out ({name})": args.out / name for name in OUT_FILES},
        inputs=[args.store, args.params, args.runs],
    )
    store = load_store(args.store)
    jobs = load_jobs(args.runs, extra=lambda job: job_metrics(params, store, job))
    write_summary(jobs, args.out, png=False)
    comparisons = compare(jobs, list(ablation["compare"]))
    io.write_json(
        args.out / "comparison.json", {"ablation": ablation["name"], "comparisons": comparisons}
    )
    log.info("ablation_eval: %d jobs -> %s", len(jobs), args.out)
    return 0
