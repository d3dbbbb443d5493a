"""Makespan of a trial-and-error task with and without a failure predictor.

Subcommands:
  derive      print the closed forms derived from the chains and compare with Eq. 9 / Eq. 1
  reactive    expected makespan of your own task without a predictor
  preemptive  expected makespan with a predictor that aborts on a negative classification
  breakeven   the classifier quality at which preemption starts to pay, along each axis
  observed    the same from observed outcome counts and mean times (YAML/JSON file)
  decide      posterior probability that preemption is faster, from observed counts
  graph       expected time to absorption of any small retry graph (YAML/JSON spec)
  stage       the DVC stage `makespan`: the model at the experiment, the Fig. 6 sweep table

Times are in seconds. A classifier is given as rates (share of failures caught, share of
successes wrongly aborted, share left undecided: `preempt.makespan.rates`) or as the
paper's joint per-attempt probabilities (count of X over all attempts).
Every value is checked: a number out of its range is refused with the range (exit 2), and
no result is printed that is not a finite number.

Only the calculators' own modules are imported (the stage's pandas and Hydra, SymPy for
derive and graph, matplotlib for a plot: where they are used), so a calculator answers
at once.

Example:
  preempt makespan reactive --p-success 0.5 --mts 32 --mtf 69
"""

from __future__ import annotations

import argparse
import logging
import textwrap
from pathlib import Path
from typing import Any

import numpy as np

from preempt import io, outpaths
from preempt.makespan.decision import (
    DEFAULT_CREDIBLE_MASS,
    DEFAULT_DRAWS,
    DEFAULT_LEVEL,
    DEFAULT_PRIOR_ALPHA,
)
from preempt.makespan.formulas import PAPER_STEP_S
from preempt.makespan.params import MAX_DRAWS, MAX_PRIOR_ALPHA, MAX_TIME_S, MakespanInputError
from preempt.numfmt import sci
from preempt.stages._help import HelpFormatter
from preempt.stages._makespan_calc import CALCULATORS
from preempt.stages.arguments import PROBABILITY, SEED, SEED_RANGE, integer, real

log = logging.getLogger(__name__)

#: The most Monte Carlo episodes the command runs (about a minute; memory stays flat).
MAX_EPISODES = 100_000_000

TIME = real(0.0, MAX_TIME_S, low_open=True)
STEP = real(0.0, MAX_TIME_S)
UNIT_OPEN = real(0.0, 1.0, low_open=True, high_open=True)
OUTCOME_NAMES = (
    ("tp", "true positive"),
    ("fn", "false negative"),
    ("tn", "true negative"),
    ("fp", "false positive"),
    ("ncs", "non-classified success"),
    ("ncf", "non-classified failure"),
)


def _shell_lines(command: str, width: int = 84) -> str:
    """`command` over lines of at most `width`, broken before a flag, joined by `\\`."""
    lines = [""]
    for part in command.replace(" --", "\0--").split("\0"):
        if lines[-1] and len(lines[-1]) + 1 + len(part) > width:
            lines.append("")
        lines[-1] = f"{lines[-1]} {part}".strip()
    return " \\\n      ".join(lines)


def _subcommand(
    sub: Any, name: str, help_text: str, description: str, example: str
) -> argparse.ArgumentParser:
    """A subcommand whose --help ends with its example."""
    return sub.add_parser(
        name,
        help=help_text,
        description=f"{textwrap.fill(description, 88)}\n\nExample:\n  "
        + _shell_lines(f"preempt makespan {name} {example}"),
        formatter_class=HelpFormatter,
    )


def _add_json(p: argparse.ArgumentParser) -> None:
    p.add_argument("--json", action="store_true", help="print the result as JSON")


def _add_task_times(p: argparse.ArgumentParser) -> None:
    """--mts and --mtf: the task's own timing, shared by both calculators."""
    within = f"in (0, {sci(MAX_TIME_S)}]"
    p.add_argument("--mts", type=TIME, required=True, help=f"mean time to success, s, {within}")
    p.add_argument("--mtf", type=TIME, required=True, help=f"mean time to failure, s, {within}")


def _add_seed_and_step(p: argparse.ArgumentParser, step_help: str) -> None:
    p.add_argument("--seed", type=SEED, default=0, help=f"seed, {SEED_RANGE}")
    p.add_argument(
        "--step-s",
        type=STEP,
        default=PAPER_STEP_S,
        help=f"{step_help}, s, in [0, {sci(MAX_TIME_S)}]",
    )


def _add_same_attempts(p: argparse.ArgumentParser) -> None:
    """--same-attempts: the switch of the rule that picks the one recommended number."""
    p.add_argument(
        "--same-attempts",
        action="store_true",
        help="MTS/MTF/MTN are measured from the same attempts as the rates or counts: "
        "recommend the continuous form, their mean makespan by construction (default: the "
        "derived form, the paper's convention)",
    )


def _add_sim(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--simulate",
        type=integer(2, MAX_EPISODES, zero_ok=True),
        default=0,
        metavar="N",
        help=f"also run N Monte Carlo episodes, N in [2, {sci(MAX_EPISODES)}] (0: none)",
    )
    _add_seed_and_step(p, "discrete time step per visit of Run for derived_s (the paper's 1 s)")


def _add_derive(sub: Any) -> None:
    d = _subcommand(
        sub,
        "derive",
        "derive the closed forms and compare with the paper",
        "Solve the chains of Fig. 3A/3B symbolically (fundamental matrix) and compare "
        "with Eq. 9 and Eq. 1 as printed.",
        "--json",
    )
    _add_json(d)


def _add_reactive(sub: Any) -> None:
    r = _subcommand(
        sub,
        "reactive",
        "makespan without a predictor (Eq. 9)",
        "Expected makespan of a task that retries after each failure until it succeeds.",
        "--p-success 0.5 --mts 32 --mtf 69 --simulate 1e5",
    )
    r.add_argument(
        "--p-success",
        type=real(0.0, 1.0, low_open=True),
        required=True,
        help="P(attempt succeeds), in (0, 1]",
    )
    _add_task_times(r)
    _add_sim(r)
    _add_same_attempts(r)
    _add_json(r)


def _add_rates(p: argparse.ArgumentParser, required: bool) -> None:
    """The task's success rate and the classifier's rates (`preempt.makespan.rates`)."""
    p.add_argument(
        "--p-success",
        type=real(0.0, 1.0, low_open=True),
        required=required,
        metavar="P",
        help="rates form: P(attempt succeeds), in (0, 1]",
    )
    for flag, what in (
        ("--catch-rate", "share of FAILURES the classifier aborts, P(Neg | failure)"),
        ("--false-abort-rate", "share of SUCCESSES it aborts, P(Neg | success)"),
    ):
        p.add_argument(
            flag, type=PROBABILITY, required=required, metavar="RATE", help=f"{what}, in [0, 1]"
        )
    p.add_argument(
        "--undecided-rate",
        type=PROBABILITY,
        default=None,
        metavar="RATE",
        help="share of attempts (of either outcome) left unclassified, in [0, 1] (default 0)",
    )
    for outcome, plural in (("success", "successes"), ("failure", "failures")):
        p.add_argument(
            f"--undecided-{outcome}-rate",
            type=PROBABILITY,
            default=None,
            metavar="RATE",
            help=f"the same for {plural} only (overrides --undecided-rate), in [0, 1]",
        )


def _add_preemptive(sub: Any) -> None:
    p = _subcommand(
        sub,
        "preemptive",
        "makespan with a failure predictor (Eq. 1)",
        "Expected makespan when attempts are aborted on a negative classification. Give "
        "the classifier EITHER as rates (--p-success, --catch-rate, --false-abort-rate, "
        "--undecided-rate: shares of the successes / failures, converted by "
        "preempt.makespan.rates) OR as the six joint per-attempt P_X summing to 1 "
        "(--p-tp ... --p-ncf). One number is recommended, with the rule that chose it (the "
        "derived form, or the continuous one with --same-attempts); see docs/makespan.md.",
        "--p-success 0.6 --catch-rate 0.85 --false-abort-rate 0.10 --undecided-rate 0.05 "
        "--mts 20 --mtf 45 --mtn 8",
    )
    _add_rates(p, required=False)
    for name, what in OUTCOME_NAMES:
        p.add_argument(
            f"--p-{name}",
            type=PROBABILITY,
            default=None,
            metavar="P",
            help=f"joint form: P({what}), in [0, 1]",
        )
    _add_task_times(p)
    _add_mtn(p)
    _add_sim(p)
    _add_same_attempts(p)
    _add_json(p)


def _add_mtn(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--mtn",
        type=TIME,
        required=True,
        help=f"mean time to a negative classification, s, in (0, {sci(MAX_TIME_S)}]",
    )


def _add_breakeven(sub: Any) -> None:
    b = _subcommand(
        sub,
        "breakeven",
        "how good must the classifier be before preemption pays?",
        "Varies each quality you control alone (catch rate, false-abort rate, undecided "
        "share of all attempts with the successes' and failures' shares scaled together, "
        "decision time MTN, and the task's success rate), the others held at your "
        "point, and prints where the saving (derived makespans) changes sign and where "
        "preemption pays. --plot FILE.png draws the region.",
        "--p-success 0.6 --catch-rate 0.85 --false-abort-rate 0.10 --mts 20 --mtf 45 "
        "--mtn 8 --plot breakeven.png",
    )
    _add_rates(b, required=True)
    _add_task_times(b)
    _add_mtn(b)
    b.add_argument(
        "--step-s",
        type=STEP,
        default=PAPER_STEP_S,
        help=f"discrete time step per attempt, s, in [0, {sci(MAX_TIME_S)}]",
    )
    b.add_argument("--plot", type=Path, default=None, metavar="FILE.png", help="draw the region")
    _add_json(b)


def _add_observed(sub: Any) -> None:
    o = _subcommand(
        sub,
        "observed",
        "the calculator from observed counts (YAML/JSON)",
        "FILE holds `counts: {tp, fn, tn, fp, ncs, ncf}` and `times: {mts_s, mtf_s, "
        "mtn_s}` (each a mean, or {mean, n}); numbers are read as YAML 1.2 reads them.",
        "counts.yaml --json",
    )
    o.add_argument("file", type=Path, help="YAML or JSON file of counts and mean times")
    _add_sim(o)
    _add_same_attempts(o)
    _add_json(o)


def _add_decide(sub: Any) -> None:
    c = _subcommand(
        sub,
        "decide",
        "should we switch to preemption? (Bayesian)",
        "Dirichlet posterior on the six outcomes, gamma posterior on each exponential "
        "mean time; P(preemption faster) and the saving.",
        "counts.yaml --level 0.9",
    )
    c.add_argument("file", type=Path, help="YAML or JSON file as for `observed`")
    c.add_argument(
        "--level",
        type=UNIT_OPEN,
        default=DEFAULT_LEVEL,
        help="recommend above this P(faster), in (0, 1)",
    )
    c.add_argument(
        "--credible-mass",
        type=UNIT_OPEN,
        default=DEFAULT_CREDIBLE_MASS,
        help="credible interval mass, in (0, 1)",
    )
    c.add_argument(
        "--prior-alpha",
        type=real(0.0, MAX_PRIOR_ALPHA, low_open=True),
        default=DEFAULT_PRIOR_ALPHA,
        help=f"Dirichlet prior per outcome, in (0, {sci(MAX_PRIOR_ALPHA)}]",
    )
    c.add_argument(
        "--draws",
        type=integer(100, MAX_DRAWS),
        default=DEFAULT_DRAWS,
        help=f"posterior draws, in [100, {sci(MAX_DRAWS)}]",
    )
    _add_seed_and_step(c, "time step per visit of Run")
    _add_json(c)


def _add_graph(sub: Any) -> None:
    g = _subcommand(
        sub,
        "graph",
        "time to absorption of any retry graph (YAML/JSON spec)",
        "FILE: states [{name, dwell_s, absorbing}], edges [{src, dst, prob, kind}], "
        "start. See preempt.makespan.spec and docs/makespan.md.",
        "examples/retry_graph.yaml --given Done",
    )
    g.add_argument("file", type=Path, help="YAML or JSON spec of the retry graph")
    g.add_argument(
        "--step-s",
        type=STEP,
        default=PAPER_STEP_S,
        help=f"time step per zero-dwell visit, s, in [0, {sci(MAX_TIME_S)}]",
    )
    g.add_argument("--given", default=None, help="also condition on ending in this state")
    _add_json(g)


def _add_stage(sub: Any) -> None:
    s = _subcommand(
        sub,
        "stage",
        "DVC stage: the model at the experiment, sweep table",
        "Reads the experiment statistics, the predictor's operating point (stage detect) "
        "and params `makespan`; writes every number (metrics JSON: Eq. 9 and Eq. 1 "
        "printed, derived, continuous, Monte Carlo, measured; the derived forms), the "
        "Fig. 6 sweep table and the headline (DVC metrics: the derived Eq. 9, Eq. 1 and "
        "saving). The report stage writes the results rows from the metrics.",
        "--stats metrics/experiment_stats.json --params params.yaml "
        "--operating-point metrics/detect_operating_point.json "
        "--metrics metrics/makespan.json --sweep metrics/makespan_sweep.csv "
        "--headline metrics/makespan_headline.json",
    )
    s.add_argument("--stats", type=Path, required=True, help="experiment statistics JSON")
    s.add_argument("--params", type=Path, required=True, help="params.yaml")
    predictor = s.add_mutually_exclusive_group(required=True)
    predictor.add_argument(
        "--operating-point", type=Path, help="the predictor's operating point JSON (stage detect)"
    )
    predictor.add_argument(
        "--placeholder-predictor",
        action="store_true",
        help="use the ASSUMED params makespan.predictor_placeholder instead (labelled so)",
    )
    s.add_argument("--metrics", type=Path, required=True, help="metrics JSON to write")
    s.add_argument("--sweep", type=Path, required=True, help="sweep table CSV to write")
    s.add_argument(
        "--headline",
        type=Path,
        required=True,
        help="DVC metrics JSON to write: Eq. 9, Eq. 1 and the saving (derived forms)",
    )


def add_arguments(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest="makespan_command", metavar="SUBCOMMAND", required=True)
    for add in (
        _add_derive,
        _add_reactive,
        _add_preemptive,
        _add_breakeven,
        _add_observed,
        _add_decide,
        _add_graph,
        _add_stage,
    ):
        add(sub)


def run(args: argparse.Namespace) -> int:
    try:
        if args.makespan_command == "stage":
            return _stage(args)
        # An overflow is reported in words by `emit` (or the library), not as numpy warnings.
        with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
            CALCULATORS[args.makespan_command](args)
        return 0
    except MakespanInputError as err:  # a bad parameter file is a UserError: `cli` says it
        log.error("%s", err)
        return 2


def read_json(path: Path, what: str) -> dict[str, Any]:
    """A JSON object from `path` through `preempt.readers` (a regular file, bounded, strict),
    with errors that name the file."""
    from preempt import readers  # beside the lazy imports of this module's other paths

    try:
        return readers.load_json_object(path, what)
    except readers.InputFileError as err:
        raise MakespanInputError(f"{err}; regenerate {what}") from None


def run_stage(
    stats_path: Path,
    cfg: dict[str, Any],
    metrics_path: Path,
    sweep_path: Path,
    operating_point: Path | None,
) -> dict[str, Any]:
    """Evaluate the model, write the sweep table and the metrics atomically; the numbers.

    `cfg` is params `makespan`; `operating_point` None: the placeholder predictor.
    """
    from preempt.analysis.makespan_model import evaluate, model_inputs  # pandas: stage only

    stats = read_json(stats_path, "experiment statistics (stage experiment_stats)")
    point = None
    if operating_point is not None:
        point = read_json(operating_point, "the predictor's operating point")
    inputs = model_inputs(stats, point, cfg, str(operating_point))
    numbers, table = evaluate(inputs, cfg, str(stats_path))
    with io.atomic_path(sweep_path) as tmp:
        table.to_csv(tmp, index=False)
    io.write_json(metrics_path, numbers)
    return numbers


def headline(numbers: dict[str, Any]) -> dict[str, float]:
    """The stage's DVC metrics: Eq. 9 and Eq. 1 (derived, the results' convention) and the
    time preemption saves; keys that no other metrics file has, so `dvc exp show` names
    them without their file's path."""
    return {
        "model_eq9_s": numbers["reactive"]["derived_s"],
        "model_eq1_s": numbers["preemptive"]["derived_s"],
        "model_saved_s": numbers["saved_s"],
    }


def _stage(args: argparse.Namespace) -> int:
    outpaths.check(
        {"--metrics": args.metrics, "--sweep": args.sweep, "--headline": args.headline},
        inputs=[args.stats, args.params, args.operating_point],
    )
    from preempt import config  # Hydra: for the stage only

    cfg = config.load_params(args.params)["makespan"]
    numbers = run_stage(args.stats, cfg, args.metrics, args.sweep, args.operating_point)
    io.write_json(args.headline, headline(numbers))
    r, p = numbers["reactive"], numbers["preemptive"]
    log.info(
        "reactive: derived %.2f s (printed %.2f, continuous %.2f, measured %.2f); "
        "preemptive: derived %.2f s (printed %.2f); wrote %s, %s, %s",
        r["derived_s"],
        r["printed_s"],
        r["continuous_s"],
        r["measured_s"],
        p["derived_s"],
        p["printed_s"],
        args.metrics,
        args.sweep,
        args.headline,
    )
    return 0
