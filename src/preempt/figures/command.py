"""Draw one paper figure: `preempt figure NAME --out paper_figures/NAME [inputs]`.

Each figure is its own DVC stage (`fig*` in dvc.yaml) so that it reruns only when what it
reads changes. `--out` is a path stem: the figure is written as `<stem>.png` plus the
other formats of `figures.formats` (and `<stem>.dot` for the Graphviz figures), each
atomically. Inputs by figure:

  fig2a_mdp_reactive, fig2b_mdp_preemptive,
  fig3a_mjp_reactive, fig3b_mjp_preemptive   --makespan metrics/makespan.json (optional:
                                             numbers beside the symbols)
  fig4b_network                              (none: the FCN of params `model`)
  fig4c_behavior_tree                        (none: drawn from preempt.bt.tree)
  fig5d_makespan_histogram, fig2c_timeline   --store data/store
  fig2d_timing_confusion                     --detect metrics/detect.json
  fig5abc_detector_traces                    --store data/store (recorded detector)
  fig6_sweep                                 --sweep metrics/makespan_sweep.csv
  fig_adoption_decision                      --decisions metrics/detect_decisions.csv

Figures in `DRAWN` take their inputs as `--input KEY=PATH` (repeatable); their module
exposes `draw(name, inputs, out, style, params) -> {format: path}` and documents its keys.
"""

from __future__ import annotations

import argparse
import json
import logging
from pathlib import Path
from typing import Any

log = logging.getLogger(__name__)

CHAIN_FIGURES = (
    "fig2a_mdp_reactive",
    "fig2b_mdp_preemptive",
    "fig3a_mjp_reactive",
    "fig3b_mjp_preemptive",
)
NAMES = (
    *CHAIN_FIGURES,
    "fig2c_timeline",
    "fig2d_timing_confusion",
    "fig4b_network",
    "fig4c_behavior_tree",
    "fig5abc_detector_traces",
    "fig5d_makespan_histogram",
    "fig6_sweep",
    "fig_adoption_decision",
)
#: name -> module exposing `draw(name, inputs, out, style, params)`; one module may draw several.
DRAWN: dict[str, str] = {
    "fig1_sequence": "preempt.figures.sequence",
    "fig4a_setup": "preempt.figures.setup",
    "fig5a_unclassified": "preempt.figures.our_traces",
    "fig5b_true_negative": "preempt.figures.our_traces",
    "fig5c_false_positive": "preempt.figures.our_traces",
    "fig_training_curves": "preempt.figures.training_curves",
    "fig_ablation": "preempt.figures.ablation",
    "fig_threshold": "preempt.figures.threshold",
    "fig_model_vs_experiment": "preempt.figures.model_vs_experiment",
    "fig_sim_calibration": "preempt.figures.sim_calibration",
    "fig_sim_closed_loop": "preempt.figures.sim_closed_loop",
}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("name", choices=(*NAMES, *DRAWN), help="which figure")
    parser.add_argument(
        "--out", type=Path, required=True, help="output path stem, e.g. paper_figures/fig6_sweep"
    )
    parser.add_argument("--params", type=Path, default=Path("params.yaml"), help="parameters")
    parser.add_argument("--store", type=Path, help="the store (fig2c, fig5abc, fig5d)")
    parser.add_argument("--makespan", type=Path, help="metrics/makespan.json (chain figures)")
    parser.add_argument("--sweep", type=Path, help="metrics/makespan_sweep.csv (fig6)")
    parser.add_argument("--detect", type=Path, help="metrics/detect.json (fig2d)")
    parser.add_argument(
        "--decisions", type=Path, help="metrics/detect_decisions.csv (fig_adoption_decision)"
    )
    parser.add_argument(
        "--input",
        action="append",
        default=[],
        metavar="KEY=PATH",
        help="an input of a figure in DRAWN (see its module's docstring); repeatable",
    )


def _inputs(pairs: list[str], name: str) -> dict[str, Path]:
    """Parse `--input KEY=PATH` pairs; every PATH must exist (it is a stage dependency)."""
    inputs: dict[str, Path] = {}
    for pair in pairs:
        key, sep, value = pair.partition("=")
        if not sep or not key or not value:
            raise SystemExit(f"preempt figure {name}: --input {pair!r} is not KEY=PATH")
        inputs[key] = _need(Path(value), f"--input {key}", name)
    return inputs


def _need(value: Path | None, flag: str, name: str) -> Path:
    if value is None:
        raise SystemExit(f"preempt figure {name}: {flag} is required")
    if not value.exists():
        raise SystemExit(f"preempt figure {name}: {flag} {value} does not exist")
    return value


def _read_json(path: Path) -> Any:
    try:
        return json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as err:
        raise SystemExit(f"{path}: not readable JSON ({err}); rerun its stage") from err


def run(args: argparse.Namespace) -> int:
    from preempt import config
    from preempt.figures.style import Style

    params = config.load_params(args.params)
    style = Style.from_params(params)
    name = args.name
    if name in DRAWN:
        import importlib

        module = importlib.import_module(DRAWN[name])
        written = module.draw(name, _inputs(args.input, name), args.out, style, params)
    elif name in CHAIN_FIGURES:
        from preempt.figures import chains

        makespan = _read_json(_need(args.makespan, "--makespan", name)) if args.makespan else None
        written = chains.make(name, args.out, style, makespan)
    elif name == "fig2d_timing_confusion":
        from preempt.figures import timing_confusion

        detect = _read_json(_need(args.detect, "--detect", name))
        written = timing_confusion.make(detect, args.out, style)
    elif name == "fig5abc_detector_traces":
        from preempt.data.store import Store
        from preempt.figures import detector_traces

        store = Store.load(_need(args.store, "--store", name))
        threshold = float(config.section(params, "data", "detector", "decision_threshold"))
        written = detector_traces.make(store, args.out, style, threshold)
    elif name == "fig4b_network":
        from preempt.figures import network

        written = network.make(config.section(params, "model"), args.out, style)
    elif name == "fig4c_behavior_tree":
        from preempt.figures import behavior_tree

        written = behavior_tree.make(args.out, style)
    elif name in ("fig5d_makespan_histogram", "fig2c_timeline"):
        from preempt.figures import histogram, timeline
        from preempt.figures.episodes import Conventions, load_attempts

        attempts = load_attempts(_need(args.store, "--store", name))
        module = histogram if name == "fig5d_makespan_histogram" else timeline
        written = module.make(attempts, args.out, style, Conventions.from_params(params))
    elif name == "fig_adoption_decision":
        import pandas as pd

        from preempt.figures import adoption

        table = pd.read_csv(_need(args.decisions, "--decisions", name))
        seed = int(config.section(params, "seed"))
        written = adoption.make(table, args.out, style, seed=seed)
    else:
        from preempt.figures import sweep

        table = sweep.read_sweep(_need(args.sweep, "--sweep", name))
        written = sweep.make(table, args.out, style)
    log.info("%s: %s", name, ", ".join(str(p) for p in written.values()))
    return 0
