"""Stage `experiment_stats`: the paper's experimental numbers, which need no classifier.

Reads the store's attempt table and writes `--out` (metrics JSON): the training failure
rate, each verification experiment's p_F, p_S, MTS, MTF and makespans with bootstrap
intervals, the saving, the rank tests and every alternative convention
(`preempt.analysis.experiment_stats`; params `stats`, `data.sample_period_s`, `seed`).
The report stage turns it into rows (`preempt.report.experiment_stats`).

Example:
  preempt experiment_stats --store data/store --params params.yaml \\
      --out metrics/experiment_stats.json
"""

from __future__ import annotations

import argparse
import logging
from pathlib import Path
from typing import Any

from preempt import config, io, outpaths
from preempt.analysis.experiment_stats import Conventions, compute
from preempt.data.store import Store

log = logging.getLogger(__name__)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--store", type=Path, required=True, help="the Parquet store")
    parser.add_argument("--params", type=Path, required=True, help="params.yaml")
    parser.add_argument("--out", type=Path, required=True, help="statistics JSON to write")


def conventions(params: dict[str, Any]) -> Conventions:
    """The stage's settings from the composed parameters (a missing key names itself)."""
    return Conventions(
        sample_period_s=float(config.section(params, "data", "sample_period_s")),
        time_source=config.section(params, "stats", "time_source"),
        ddof=int(config.section(params, "stats", "sd_ddof")),
        resamples=int(config.section(params, "stats", "bootstrap_resamples")),
        confidence=float(config.section(params, "stats", "confidence")),
        seed=int(config.section(params, "seed")),
    )


def run(args: argparse.Namespace) -> int:
    outpaths.check({"--out": args.out}, inputs=[args.store, args.params])
    out = compute(Store.load(args.store).attempts, conventions(config.load_params(args.params)))
    io.write_json(args.out, out)
    r, p = out["reactive"], out["preemptive"]
    log.info(
        "reactive %.1f ± %.1f s, preemptive %.1f ± %.1f s over %d/%d episodes; saving %.1f %%; "
        "Kruskal-Wallis p = %.3g",
        r["makespan_mean_s"],
        r["makespan_sd_s"],
        p["makespan_mean_s"],
        p["makespan_sd_s"],
        r["episodes"],
        p["episodes"],
        out["savings_pct"],
        out["kruskal_wallis"]["p"],
    )
    return 0
