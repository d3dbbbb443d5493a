"""Write dvc.yaml's figure stages from the figure registry (a tool, not a DVC stage).

Run it after adding a figure to `preempt.figures.registry` or changing its inputs or
params: it replaces the lines between dvc.yaml's two figure-stage marker lines by one
stage per figure, depending on the figure's inputs and on the package `src/preempt`
(`preempt.figures.dvc_stages`; decisions 0003 and 0041). The outputs are the formats of
params `figures.formats`. `--check` writes nothing and exits 1 if dvc.yaml differs.

Example:
  preempt figure_stages --dvc dvc.yaml --params params.yaml
"""

from __future__ import annotations

import argparse
import logging
from pathlib import Path

from preempt import config, io, outpaths
from preempt.figures import dvc_stages

log = logging.getLogger(__name__)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--dvc", type=Path, required=True, help="dvc.yaml")
    parser.add_argument("--params", type=Path, required=True, help="params.yaml")
    parser.add_argument("--check", action="store_true", help="only say whether it is current")


def run(args: argparse.Namespace) -> int:
    outpaths.check({"--dvc": args.dvc}, inputs=[args.params])  # rewritten in place
    formats = tuple(config.section(config.load_params(args.params), "figures", "formats"))
    stages = dvc_stages.figure_stages(formats)
    current = args.dvc.read_text()
    try:
        wanted = dvc_stages.splice(current, dvc_stages.render(stages))
    except ValueError as err:
        log.error("%s: %s", args.dvc, err)
        return 2
    if wanted == current:
        log.info("%s: the %d figure stages are current", args.dvc, len(stages))
        return 0
    if args.check:
        log.error("%s: figure stages differ from the registry; run without --check", args.dvc)
        return 1
    io.write_text(args.dvc, wanted)
    log.info("%s: wrote %d figure stages", args.dvc, len(stages))
    return 0
