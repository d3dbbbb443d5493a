"""Stage `fetch`: download (or take from $PREEMPT_DATA_MIRROR) the pinned dataset archive,
verify every file against the committed SHA-256 manifest and install it atomically.

Reads params `data.source`. Without network, set PREEMPT_DATA_MIRROR to a folder holding
<repo>-<commit>.tar.gz (e.g. ../shared/datasets); the variable is not a DVC dependency
because the manifest makes either source give the same bytes (`preempt.data.fetch`).

Example:
  PREEMPT_DATA_MIRROR=../shared/datasets preempt fetch --params params.yaml --out data/raw
"""

from __future__ import annotations

import argparse
import logging
from pathlib import Path

from preempt import config, io, outpaths
from preempt.data.fetch import FetchError, Source, fetch, mirror_from_env, read_manifest

log = logging.getLogger(__name__)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", type=Path, required=True, help="where the dataset goes")
    parser.add_argument("--params", type=Path, required=True, help="params.yaml")
    parser.add_argument("--force", action="store_true", help=outpaths.FORCE_HELP)


def run(args: argparse.Namespace) -> int:
    source = Source.from_params(config.load_params(args.params)["data"]["source"])
    mirror = mirror_from_env()
    try:
        outpaths.check(
            dirs={"--out": args.out},
            inputs=[args.params, source.manifest, mirror / source.archive_name if mirror else None],
            force=args.force,
            writes=read_manifest(source.manifest),
        )
        with io.output_dirs(args.out, force=args.force):
            fetch(source, args.out, mirror)
    except FetchError as err:
        log.error("%s", err)
        return 1
    return 0
