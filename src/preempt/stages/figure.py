"""Stage `figure` (one DVC stage per figure, named after it): draw one paper figure.

Writes `<out>.png` and the other formats of params `figures.formats` (and `<out>.dot`
for the Graphviz figures), each atomically. `preempt.figures.registry` says which
module draws NAME and which `--input KEY=PATH` it reads: every key it lists is
required, no other is accepted, and each PATH must exist. dvc.yaml's figure stages are
generated from the same registry (`preempt figure_stages`; decision 0003).

The drawing module is imported by the name the registry gives, after the arguments are
read, so that a figure imports its own drawing code only (not every figure's torch,
MuJoCo and simulator imports).

Example:
  preempt figure fig6_sweep --out paper_figures/fig6_sweep --params params.yaml \\
      --input sweep=metrics/makespan_sweep.csv --input stats=metrics/experiment_stats.json
"""

from __future__ import annotations

import argparse
import importlib
import logging
from pathlib import Path

from preempt import config, outpaths, readers, tables
from preempt.data.store import StoreError
from preempt.figures.registry import FIGURES, Figure
from preempt.figures.style import FigureInputError, Style

log = logging.getLogger(__name__)


def _inputs_table() -> str:
    """Each figure's `--input` keys and the paths its stage passes (the --help epilog)."""
    lines = ["figures and their inputs (as their DVC stages pass them):"]
    for name, figure in FIGURES.items():
        pairs = " ".join(f"{k}={p}" for k, p in figure.inputs.items()) or "(none)"
        lines.append(f"  {name:<26} {pairs}")
    return "\n".join(lines)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("name", choices=tuple(FIGURES), metavar="NAME", help="which figure")
    parser.add_argument(
        "--out", type=Path, required=True, help="output path stem, e.g. paper_figures/fig6_sweep"
    )
    parser.add_argument("--params", type=Path, required=True, help="params.yaml")
    parser.add_argument(
        "--input",
        action="append",
        default=[],
        metavar="KEY=PATH",
        help="an input of the figure, by its key (repeatable; see below)",
    )
    parser.epilog = _inputs_table()


def checked_inputs(name: str, figure: Figure, pairs: list[str]) -> dict[str, Path]:
    """The `--input KEY=PATH` pairs by key: each key the figure reads, once, naming a file
    or folder that exists."""
    inputs: dict[str, Path] = {}
    for pair in pairs:
        key, sep, value = pair.partition("=")
        if not sep or not key or not value:
            raise FigureInputError(f"preempt figure {name}: --input {pair!r} is not KEY=PATH")
        path = Path(value)
        if key not in figure.inputs:
            known = ", ".join(figure.inputs) or "none"
            raise FigureInputError(f"preempt figure {name}: no input {key!r} (it reads: {known})")
        if key in inputs:
            raise FigureInputError(f"preempt figure {name}: --input {key} given twice")
        if not path.exists():
            raise FigureInputError(
                f"preempt figure {name}: --input {key}={path}: no such file or folder "
                "(run the stage that writes it)"
            )
        try:
            check_input(path, f"the figure's input {key}")
        except readers.InputFileError as err:
            raise FigureInputError(f"preempt figure {name}: --input {key}: {err}") from None
        inputs[key] = path
    missing = [k for k in figure.inputs if k not in inputs]
    if missing:
        needed = " ".join(f"--input {k}={figure.inputs[k]}" for k in missing)
        raise FigureInputError(f"preempt figure {name}: needs {needed}")
    return inputs


def check_input(path: Path, what: str) -> None:
    """Read `path` as its figure will, bounded (`preempt.readers`, `preempt.tables`), so a
    bad file is one line naming its key before drawing starts: a folder holds only regular
    files and folders; JSON is strict and shallow, CSV/TSV parse, any other file is regular."""
    if path.is_dir():
        for entry in path.iterdir():
            if not entry.is_dir():
                readers.require_regular(entry, what)
    elif path.suffix == ".json":
        readers.load_json(path, what)
    elif path.suffix in (".csv", ".tsv"):
        tables.table(path, what, sep="\t" if path.suffix == ".tsv" else ",")
    else:
        readers.require_regular(path, what)


def run(args: argparse.Namespace) -> int:
    figure = FIGURES[args.name]
    inputs = checked_inputs(args.name, figure, args.input)
    params = config.load_params(args.params)
    style = Style.from_params(params)
    outpaths.check_name("--out", args.out)
    outpaths.check(
        {
            f"--out (.{s})": args.out.with_name(f"{args.out.name}.{s}")
            for s in figure.suffixes(style.formats)
        },
        inputs=[args.params, *inputs.values()],
    )
    module = importlib.import_module(figure.module_name)
    try:
        written = module.draw(args.name, inputs, args.out, style, params)
    except StoreError as err:  # a --input folder that is not a store (not a UserError)
        raise FigureInputError(
            f"preempt figure {args.name}: {readers.cut(str(err), 300)}"
        ) from None
    log.info("%s: %s", args.name, ", ".join(str(p) for p in written.values()))
    return 0
