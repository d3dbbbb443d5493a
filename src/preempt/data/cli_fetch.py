"""Stage `fetch`: download (or take from $PREEMPT_DATA_MIRROR) the pinned dataset archive,
verify every file against the committed SHA-256 manifest and install it atomically.

Reads params.yaml `data.source`. Without network, set PREEMPT_DATA_MIRROR to a folder
holding <repo>-<commit>.tar.gz (e.g. ../shared/datasets).
"""

from __future__ import annotations

import argparse
import logging

from preempt import io
from preempt.paths import PARAMS_FILE, RAW_DIR

log = logging.getLogger(__name__)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", default=str(RAW_DIR), help="where the dataset goes (data/raw)")
    parser.add_argument("--params", default=str(PARAMS_FILE), help="parameter file")
    parser.add_argument("--force", action="store_true", help=io.FORCE_HELP)


def run(args: argparse.Namespace) -> int:
    from preempt import config
    from preempt.data.fetch import FetchError, Source, fetch, mirror_from_env

    params = config.load_params(args.params)
    source = Source.from_params(config.section(params, "data", "source"))
    try:
        with io.output_dirs(args.out, force=args.force):
            fetch(source, args.out, mirror_from_env())
    except FetchError as err:
        log.error("%s", err)
        return 1
    return 0
