"""Stage `report`: the results table from every stage's metrics.

Builds each section of `preempt.report` (in its `SECTIONS` order) from the metrics JSON
named by `--input KEY=PATH`, merges them, and writes `paper_figures/results.json` (a list
of rows `{id, quantity, paper, reproduced, unit, note}`), its rendering `results.md` and
the keyed metrics file (every row's reproduced and paper value), and the headline numbers
(`preempt.report.rows.HEADLINE`), the one file DVC declares as metrics.

Example:
  preempt report --input experiment_stats=metrics/experiment_stats.json \\
      --params params.yaml --json paper_figures/results.json \\
      --md paper_figures/results.md --metrics paper_figures/metrics.json \\
      --headline paper_figures/headline.json
"""

from __future__ import annotations

import argparse
import logging
from pathlib import Path
from types import ModuleType
from typing import Any

from preempt import config, io, outpaths
from preempt.errors import UserError
from preempt.readers import InputFileError, cut, load_json_object, quote
from preempt.report import SECTIONS
from preempt.report import rows as results

log = logging.getLogger(__name__)


def _key_path(text: str) -> tuple[str, Path]:
    key, sep, path = text.partition("=")
    if not sep or not key or not path:
        raise argparse.ArgumentTypeError(f"expected KEY=PATH, got {text!r}")
    return key, Path(path)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--input",
        type=_key_path,
        action="append",
        default=[],
        metavar="KEY=PATH",
        help="a stage's metrics JSON, by the key its report section reads (repeatable)",
    )
    parser.add_argument("--params", type=Path, required=True, help="params.yaml")
    parser.add_argument("--json", type=Path, required=True, help="results.json to write")
    parser.add_argument("--md", type=Path, required=True, help="results.md to write")
    parser.add_argument(
        "--metrics", type=Path, required=True, help="{id: {reproduced, paper}} of every row"
    )
    parser.add_argument(
        "--headline", type=Path, required=True, help="the headline numbers: dvc metrics"
    )


def section_keys(section: ModuleType) -> tuple[str, ...]:
    """The `--input` keys a report section reads (its module's `*KEY` constants)."""
    return tuple(
        getattr(section, name) for name in ("KEY", "SUMMARY_KEY", "COMPARISON_KEY")
        if hasattr(section, name)
    )  # fmt: skip


#: every key some section reads; `crossfit_NAME` (a zoo model's cross-fit) besides
KNOWN_KEYS = tuple(key for section in SECTIONS for key in section_keys(section))
EXTRA_PREFIX = "crossfit_"


def read_inputs(pairs: list[tuple[str, Path]]) -> dict[str, Any]:
    """Parse every input file, by key; a missing, unknown, repeated or malformed one is a
    one-line error (files through `preempt.readers`: regular, bounded, strict JSON)."""
    metrics: dict[str, Any] = {}
    for key, path in pairs:
        if key in metrics:
            raise UserError(f"report: --input {key} given twice")
        if key not in KNOWN_KEYS and not key.startswith(EXTRA_PREFIX):
            raise UserError(
                f"report: --input {quote(key)}: no section reads it; the keys are "
                f"{', '.join(KNOWN_KEYS)} and {EXTRA_PREFIX}NAME"
            )
        try:
            metrics[key] = load_json_object(path, f"the metrics JSON of --input {key}")
        except InputFileError as err:
            raise UserError(f"report: --input {key}: cannot read metrics: {err}") from None
    missing = [key for key in KNOWN_KEYS if key not in metrics]
    if missing:
        raise UserError(
            f"report: {' '.join(f'--input {key}=PATH' for key in missing)} missing (each "
            "section needs its stage's metrics; dvc.yaml's report stage names them)"
        )
    return metrics


def build(metrics: dict[str, Any], params: dict[str, Any]) -> list[results.Fragment]:
    """Every section of `preempt.report`, in table order; a section that cannot read its
    input (a file of another stage, a string where a number belongs) is one line."""
    built = []
    for section in SECTIONS:
        try:
            built.append(section.fragment(metrics, params))
        except (KeyError, IndexError, TypeError, ValueError, AttributeError) as err:
            given = ", ".join(f"--input {k}" for k in section_keys(section)) or "params"
            raise UserError(
                f"report: section {section.__name__.rsplit('.', 1)[-1]} cannot read {given} "
                f"({type(err).__name__}: {cut(str(err), 80)}); is it the file its stage "
                "writes, from this version?"
            ) from err
    return built


def run(args: argparse.Namespace) -> int:
    outpaths.check(
        {flag: getattr(args, flag[2:]) for flag in ("--json", "--md", "--metrics", "--headline")},
        inputs=[args.params, *(path for _key, path in args.input)],
    )
    params = config.load_params(args.params)
    built = build(read_inputs(args.input), params)
    table = results.merge(built)
    missing = [r.id for r in table.rows if r.reproduced is None]
    headline = results.headline(table)
    results.write_table(table, args.json, args.md, args.metrics)
    io.write_json(args.headline, headline)
    log.info("wrote %s and %s: %d rows", args.json, args.md, len(table.rows))
    if missing:
        log.warning("rows without a reproduced value: %s", ", ".join(missing))
    return 0
