"""Stage `report`: merge every stage's results fragment into the results table.

Reads `metrics/results/<stage>.json` fragments in the order given and writes
`paper_figures/results.json` (a list of rows `{id, quantity, paper, reproduced, unit,
note}`, declared as DVC metrics) and its rendering `paper_figures/results.md`.
"""

from __future__ import annotations

import argparse
import logging
from pathlib import Path

from preempt import results
from preempt.paths import PAPER_FIGURES

log = logging.getLogger(__name__)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("fragments", nargs="+", type=Path, help="results fragments, in order")
    parser.add_argument("--json", type=Path, default=PAPER_FIGURES / "results.json")
    parser.add_argument("--md", type=Path, default=PAPER_FIGURES / "results.md")
    parser.add_argument(
        "--metrics",
        type=Path,
        default=PAPER_FIGURES / "metrics.json",
        help="{id: {reproduced, paper}}, the form `dvc metrics show` lists",
    )


def run(args: argparse.Namespace) -> int:
    table = results.merge([results.Fragment.read(p) for p in args.fragments])
    missing = [r.id for r in table.rows if r.reproduced is None]
    results.write_table(table, args.json, args.md, args.metrics)
    log.info("wrote %s and %s: %d rows", args.json, args.md, len(table.rows))
    if missing:
        log.warning("rows without a reproduced value: %s", ", ".join(missing))
    return 0
