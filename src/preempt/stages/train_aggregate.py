"""Tool `train_aggregate`: tabulate finished Hydra training sweeps, mean ± SD over seeds.

Reads every job's metrics.json of the sweeps given (`python -m preempt.stages.train -m
...`), groups the jobs by configuration and writes OUT/summary.{csv,json,md,png}
(`preempt.training.aggregate`; SD with ddof 1, empty with one seed).

Example:
  preempt train_aggregate multirun/2024-01-01/12-00-00 --out multirun/2024-01-01/12-00-00
"""

from __future__ import annotations

import argparse
from pathlib import Path

from preempt import outpaths
from preempt.training.aggregate import load_jobs, write_summary


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "sweep", type=Path, nargs="+", help="multirun folders (multirun/<date>/<time>)"
    )
    parser.add_argument("--out", type=Path, required=True, help="folder of the summary files")


#: the files `write_summary` writes into --out
SUMMARY_FILES = ("summary.csv", "summary.json", "summary.md", "summary.png")


def run(args: argparse.Namespace) -> int:
    outpaths.check(
        {f"--out ({name})": args.out / name for name in SUMMARY_FILES},
        inputs=[job for sweep in args.sweep for job in sweep.glob("*/metrics.json")],
    )
    write_summary(load_jobs(*args.sweep), args.out)
    return 0
