"""The `preempt` command: one subcommand per pipeline stage, plus the user-facing tools.

Each subcommand lives in its own module, which exposes `add_arguments(parser)` and
`run(args) -> int`; this file only wires them together. Only the module of the command
being run is imported (`preempt --help` imports none), so every other module may import
what it needs at its top. Nothing imports this module.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import signal
import sys
from collections.abc import Sequence
from types import FrameType

from preempt import __version__
from preempt import log as plog
from preempt.errors import UserError
from preempt.stages._help import CommandParser, HelpFormatter

#: command (= its module in `preempt.stages` = its DVC stage) -> one-line help, in --help order
COMMANDS: dict[str, str] = {
    "compose_params": "write params.yaml from conf/ (as DVC does)",
    "fetch": "stage: fetch and verify the dataset into data/raw",
    "validate": "check attempt CSVs; print file:line: problem",
    "preprocess": "stage: attempt CSVs -> the Parquet store",
    "experiment_stats": "stage: the paper's experimental statistics",
    "train": "stage: train the FCN failure predictor; export it",
    "train_aggregate": "tabulate a training sweep: mean ± SD",
    "ablation": "stage: the training ablation grid: fit and export every job",
    "ablation_eval": "stage: the ablation's table and paired comparisons from its weights",
    "detect": "stage: early failure detection; Eq. 1 from its confusion",
    "zoo_train": "stage: train one zoo model with its budget",
    "crossfit": "stage: K-fold cross-fit one zoo model; the fold models",
    "crossfit_eval": "stage: a cross-fit's out-of-fold traces and calibration",
    "crossfit_extra": "stage: a cross-fit with extra training data; the fold models",
    "crossfit_extra_eval": "stage: the cross-fit with extra data against the plain one",
    "crossfit_pretrain": "stage: a cross-fit pretrained on the simulator; the fold models",
    "crossfit_pretrain_eval": "stage: the pretrained cross-fit against the plain one",
    "zoo": "stage: every zoo model, paper and CV-selected rules; the best",
    "makespan": "makespan model: calculator, break-even, decision, stage",
    "threshold": "choose the makespan-optimal rule from your classifier's score traces",
    "report": "stage: the results table (results.json/.md) from the metrics",
    "sim_calibration": "stage: simulated success rate vs pose noise",
    "collect": "stage: simulated BT attempts in the dataset's CSVs",
    "sim_closed_loop": "stage: sim detector, both policies",
    "figure": "stage: draw one paper figure (PNG + PDF)",
    "figure_stages": "write dvc.yaml's figure stages from the figure registry",
    "timings": "the stage-times table from the timings record (metrics/timings)",
}

log = logging.getLogger("preempt")


def _chosen(argv: Sequence[str]) -> str | None:
    """The subcommand named on the command line (the first word that is one), if any."""
    return next((word for word in argv if word in COMMANDS), None)


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The argument parser; only `command`'s module is imported and given its arguments.

    Every parser below it is a `CommandParser` too (argparse builds subparsers of their
    parent's class): no abbreviations, and typos refused with their fix.
    """
    parser = CommandParser(
        prog="preempt",
        description="Decide when a robot should give up on a failing attempt "
        "(Watson & Correll's preemptive makespan model, reproduced).",
        epilog="Example: preempt makespan reactive --p-success 0.5 --mts 32 --mtf 69\n"
        "Every command has --help with an example.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--version", action="version", version=f"preempt {__version__}")
    parser.add_argument("-v", "--verbose", action="count", default=0, help="debug logging")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name, help_text in COMMANDS.items():
        if name != command:
            sub.add_parser(name, help=help_text)
            continue
        module = importlib.import_module(f"preempt.stages.{name}")
        cmd = sub.add_parser(
            name,
            help=help_text,
            description=(module.__doc__ or help_text).strip(),
            formatter_class=HelpFormatter,
        )
        module.add_arguments(cmd)
        cmd.set_defaults(_run=module.run)
    return parser


class Terminated(KeyboardInterrupt):
    """SIGTERM (`kill`, a batch scheduler, `timeout`), raised where the program is, as Ctrl-C
    is: the atomic writers of `preempt.io` remove their temporaries on the way out."""


def _terminate(signum: int, frame: FrameType | None) -> None:
    raise Terminated


#: exit status after Ctrl-C (SIGINT) and after SIGTERM: 128 + the signal, as a shell reports
EXIT_INTERRUPTED, EXIT_TERMINATED = 128 + signal.SIGINT, 128 + signal.SIGTERM


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the console script; returns the exit status."""
    argv = sys.argv[1:] if argv is None else list(argv)
    previous = signal.signal(signal.SIGTERM, _terminate)
    try:
        args = build_parser(_chosen(argv)).parse_args(argv)
        plog.setup(args.verbose)
        return int(args._run(args) or 0)
    except UserError as err:  # a bad file, flag, key or output: one line, no traceback
        log.error("%s", err)
        return 2
    except KeyboardInterrupt as err:  # also while a command's module is still being imported
        what = "terminated (SIGTERM)" if isinstance(err, Terminated) else "interrupted"
        log.error("%s; outputs are written atomically, so nothing half-written is left", what)
        return EXIT_TERMINATED if isinstance(err, Terminated) else EXIT_INTERRUPTED
    finally:  # a caller's own handler back (None: one not installed from Python)
        signal.signal(signal.SIGTERM, signal.SIG_DFL if previous is None else previous)


if __name__ == "__main__":
    sys.exit(main())
