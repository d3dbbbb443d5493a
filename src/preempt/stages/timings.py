"""Tool `timings`: the stage-times table from the timings record.

Every stage that measures its wall time writes `metrics/timings/<stage>.json` (its
`--timings` option, `preempt.timings`): seconds and the host they were taken on, kept
out of every DVC output so that those stay byte-reproducible (decision 0040). This
tool turns the record into the markdown table `docs/timings.md` includes.

Example:
  preempt timings --record metrics/timings --out docs/stage_times.md
"""

from __future__ import annotations

import argparse
import logging
from pathlib import Path

from preempt import io, outpaths, timings
from preempt.errors import UserError

log = logging.getLogger(__name__)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--record", type=Path, default=timings.ROOT, help="the timings record's folder"
    )
    parser.add_argument("--out", type=Path, required=True, help="markdown table to write")


def run(args: argparse.Namespace) -> int:
    outpaths.check({"--out": args.out}, inputs=[args.record])
    if not args.record.is_dir():
        raise UserError(
            f"--record {args.record}: no such folder; run stages with --timings "
            "(dvc.yaml passes it) to fill it"
        )
    try:
        records = timings.load(args.record)
    except ValueError as err:
        raise UserError(f"--record: {err}") from None
    io.write_text(args.out, timings.markdown(records))
    log.info("%d stage runs -> %s", len(records), args.out)
    return 0
