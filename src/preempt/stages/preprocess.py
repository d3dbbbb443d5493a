"""Stage `preprocess`: parse every attempt CSV of the fetched dataset into the columnar
store (attempts.parquet, samples.parquet), with contact index and detector summary.

Refuses (exit 1) any file not in the dataset's format, listing `file:line: problem`
exactly as `preempt validate` does. Reads params `data`.

Example:
  preempt preprocess --raw data/raw --params params.yaml --out data/store
"""

from __future__ import annotations

import argparse
import logging
import sys
import time
from pathlib import Path

from preempt import config, io
from preempt.data.preprocess import Settings, build_store
from preempt.data.store import Store
from preempt.data.validate import ValidationError

log = logging.getLogger(__name__)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--raw",
        nargs="+",
        type=Path,
        required=True,
        help="dataset root(s) holding the experiment folders (a path given twice counts "
        "once); each experiment folder must be under exactly one",
    )
    parser.add_argument("--out", type=Path, required=True, help="the store folder to write")
    parser.add_argument("--params", type=Path, required=True, help="params.yaml")
    parser.add_argument("--force", action="store_true", help=io.FORCE_HELP)


def _log_counts(store: Store, out: Path, seconds: float) -> None:
    """Attempts and successes per experiment, then the totals."""
    counts = store.attempts.groupby("experiment", sort=False)["success"].agg(["size", "sum"])
    for key, row in counts.iterrows():
        log.info("%s: %d attempts, %d successes", key, row["size"], row["sum"])
    log.info(
        "wrote %s: %d attempts, %d samples in %.1f s",
        out,
        store.n_attempts,
        store.ft.shape[0],
        seconds,
    )


def run(args: argparse.Namespace) -> int:
    settings = Settings.from_params(config.load_params(args.params)["data"])
    io.check_distinct([args.out], args.raw)
    t0 = time.perf_counter()
    with io.output_dirs(args.out, force=args.force):
        try:
            store = build_store(args.raw, settings)
        except ValidationError as err:
            for problem in err.problems:
                sys.stdout.write(f"{problem}\n")
            files = len({p.file for p in err.problems})
            log.error("refusing to build the store: %d file(s) have problems (listed above)", files)
            return 1
        store.save(args.out)
    _log_counts(store, args.out, time.perf_counter() - t0)
    return 0
