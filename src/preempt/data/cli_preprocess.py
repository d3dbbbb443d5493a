"""Stage `preprocess`: parse every attempt CSV of the fetched dataset into the columnar
store (attempts.parquet, samples.parquet), with contact index and detector summary.

Refuses (exit 1) any file not in the dataset's format, listing `file:line: problem`
exactly as `preempt validate` does. Reads params.yaml `data`.
"""

from __future__ import annotations

import argparse
import logging
import sys

from preempt import io
from preempt.paths import PARAMS_FILE, RAW_DIR, STORE_DIR

log = logging.getLogger(__name__)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--raw",
        nargs="+",
        default=[str(RAW_DIR)],
        help="dataset root(s) holding the experiment folders (data/raw; a path given twice "
        "counts once); each experiment folder must be under exactly one",
    )
    parser.add_argument("--out", default=str(STORE_DIR), help="the store (data/store)")
    parser.add_argument("--params", default=str(PARAMS_FILE), help="parameter file")
    parser.add_argument("--force", action="store_true", help=io.FORCE_HELP)


def run(args: argparse.Namespace) -> int:
    import time

    from preempt import config
    from preempt.data.preprocess import Settings, build_store
    from preempt.data.validate import ValidationError

    settings = Settings.from_params(config.section(config.load_params(args.params), "data"))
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
    counts = store.attempts.groupby("experiment", sort=False)["success"].agg(["size", "sum"])
    for key, row in counts.iterrows():
        log.info("%s: %d attempts, %d successes", key, row["size"], row["sum"])
    log.info(
        "wrote %s: %d attempts, %d samples in %.1f s",
        args.out,
        store.n_attempts,
        store.ft.shape[0],
        time.perf_counter() - t0,
    )
    return 0
