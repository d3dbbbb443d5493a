"""Write params.yaml as the composition of conf/ (what DVC's Hydra integration does).

`params.yaml` is committed and must always equal this composition (a test checks it);
run this after editing conf/. The composition is checked against `preempt.schema` first:
a bad override is one line naming the key, and params.yaml is left as it was.

Example:
  preempt compose_params model=gru train=ci --out params.yaml
"""

from __future__ import annotations

import argparse
import logging

from preempt import config, io, outpaths
from preempt.paths import CONF_DIR

log = logging.getLogger(__name__)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("overrides", nargs="*", help="Hydra overrides, e.g. model=gru")
    parser.add_argument("--out", required=True, help="where to write, e.g. params.yaml")


def run(args: argparse.Namespace) -> int:
    outpaths.check({"--out": args.out}, inputs=[CONF_DIR])
    params = config.compose(args.overrides)
    io.write_text(args.out, config.dump_params(params))
    log.info("wrote %s", args.out)
    return 0
