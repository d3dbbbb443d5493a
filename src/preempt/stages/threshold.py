"""Choose the makespan-optimal decision rule for your own classifier from its score traces.

SCORES is a CSV with the header `attempt,time_s,score,outcome[,duration_s][,session]`: one
row per score your classifier emitted during an attempt (time_s from the attempt's start,
score = its P(failure) in [0, 1], outcome success/failure of the attempt, session any text
naming when it was recorded); see docs/formats.md, examples/scores.csv and
examples/scores_sessions.csv. The rule aborts an attempt when the score exceeds θ from
its δ-th row on; θ and δ are chosen by K-fold cross-validation of Eq. 1 (the zoo's rule
search, `preempt.analysis.select`); with two or more sessions each fold is whole
sessions, so every attempt is judged by a rule chosen without its session, and each
session's out-of-fold makespan is printed too. Prints the rule, its cross-validated
makespan with a bootstrap interval, the reactive makespan of the same attempts and the
saving, and what the interval covers; --counts writes the rule's out-of-fold outcome
counts for `preempt makespan decide`, --plot the threshold curve.

Example:
  preempt threshold examples/scores.csv --folds 5 --plot threshold.png --counts counts.yaml
  preempt threshold examples/scores_sessions.csv --json
"""

from __future__ import annotations

import argparse
import json
import logging
import re
import sys
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from preempt import io, outpaths
from preempt.analysis.threshold import (
    DEFAULT_BOOTSTRAP,
    DEFAULT_THRESHOLDS,
    choose_rule,
    read_scores,
)
from preempt.readers import cut
from preempt.stages.arguments import SEED, SEED_RANGE, integer, real

log = logging.getLogger(__name__)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("scores", type=Path, help="the scores CSV (docs/formats.md)")
    parser.add_argument(
        "--thresholds",
        type=real(0.0, 1.0, low_open=True),
        nargs="+",
        default=None,
        metavar="θ",
        help="thresholds to try, each in (0, 1] (default 0.50, 0.51, ..., 0.99, 0.995, 0.999)",
    )
    parser.add_argument(
        "--start-offsets",
        type=integer(0, 10**6),
        nargs="+",
        default=[0],
        metavar="ROWS",
        help="start offsets δ to try, in rows of each attempt, in [0, 1e6]",
    )
    parser.add_argument(
        "--folds",
        type=integer(2, 1000),
        default=5,
        help="CV folds, in [2, 1000]; with sessions, folds of whole sessions (one session "
        "per fold when there are at most this many)",
    )
    parser.add_argument(
        "--bootstrap",
        type=integer(100, 100_000),
        default=DEFAULT_BOOTSTRAP,
        help="bootstrap resamples of the attempts (within each session), in [100, 1e5]",
    )
    parser.add_argument(
        "--interval-mass",
        type=real(0.0, 1.0, low_open=True, high_open=True),
        default=0.95,
        help="the intervals' mass, in (0, 1)",
    )
    parser.add_argument(
        "--seed", type=SEED, default=0, help=f"folds and bootstrap seed, {SEED_RANGE}"
    )
    parser.add_argument(
        "--plot", type=Path, default=None, metavar="FILE.png", help="draw the curve"
    )
    parser.add_argument(
        "--counts", type=Path, default=None, metavar="FILE.yaml", help="write the rule's counts"
    )
    parser.add_argument("--json", action="store_true", help="print the result as JSON")


def run(args: argparse.Namespace) -> int:
    outpaths.check({"--counts": args.counts, "--plot": args.plot}, inputs=[args.scores])
    scores = read_scores(args.scores)
    traces = scores.traces
    thresholds = DEFAULT_THRESHOLDS if args.thresholds is None else np.array(args.thresholds)
    choice = choose_rule(
        traces,
        np.unique(thresholds),
        np.unique(args.start_offsets),
        folds=args.folds,
        seed=args.seed,
        bootstrap=args.bootstrap,
        mass=args.interval_mass,
        session=scores.session,
    )
    out = choice.as_dict()
    if args.counts is not None:
        counts = choice.counts(traces)
        with io.atomic_path(args.counts) as tmp:
            tmp.write_text(yaml.safe_dump(counts, sort_keys=False))
        out["counts_file"] = str(args.counts)
    if args.plot is not None:
        from preempt.figures import rule_curve  # matplotlib only when a plot is asked for

        out["plot"] = str(rule_curve.draw(choice, args.plot))
    text = json.dumps(out, indent=2, allow_nan=False) if args.json else _words(out)
    sys.stdout.write(text + "\n")
    return 0


def _words(out: dict[str, Any]) -> str:
    """The choice in words: the rule, its prediction, the baseline, the decision and what
    the interval covers (per session where there are sessions)."""
    rule, mass = out["rule"], 100 * out["interval_mass"]
    lo, hi = out["predicted_interval_s"]
    slo, shi = out["saving_interval_s"]
    verdict = (
        "PREEMPT with this rule"
        if out["preempt"]
        else "stay reactive (the saving's interval reaches 0 or below)"
    )
    lines = [
        f"rule: abort when score > {rule['threshold']:.4g}, from row {rule['start_offset_rows']} "
        "of each attempt on (chosen on all attempts)",
        f"predicted makespan ({out['cross_validation']}, out of fold, Eq. 1 derived): "
        f"{out['predicted_makespan_s']:.2f} s "
        f"({mass:.0f} % bootstrap interval {lo:.2f} .. {hi:.2f} s)",
        f"in sample at this rule: {out['in_sample_makespan_s']:.2f} s; "
        f"reactive from the same {out['attempts']} attempts (Eq. 9 derived): "
        f"{out['reactive_s']:.2f} s",
        f"saving: {out['saving_s']:+.2f} s ({mass:.0f} % interval {slo:+.2f} .. {shi:+.2f} s)",
        f"decision: {verdict}",
    ]
    if out["per_session"] is None:
        first, *rest = re.split(r"(?<=\.) ", out["caveat"])  # a sentence a line
        lines += [f"caveat: {first}", *(f"  {r}" for r in rest)]
    else:
        lines += _session_lines(out)
    lines += [f"wrote {out[k]}" for k in ("counts_file", "plot") if k in out]
    return "\n".join(lines)


#: the most sessions named one by one in the words (all of them are in --json)
SHOWN_SESSIONS = 6


def _session_lines(out: dict[str, Any]) -> list[str]:
    """Each session's out-of-fold makespan, and their spread against the interval."""
    rows = out["per_session"]
    shown = [
        f"{cut(r['session'])} {_seconds(r['makespan_s'])} ({r['attempts']} attempts)"
        for r in rows[:SHOWN_SESSIONS]
    ]
    more = f"; {len(rows) - SHOWN_SESSIONS} more in --json" if len(rows) > SHOWN_SESSIONS else ""
    spread, (lo, hi) = out["between_sessions_s"], out["predicted_interval_s"]
    between = (
        "no session has a defined out-of-fold makespan"
        if spread["min"] is None
        else f"{spread['min']:.2f} .. {spread['max']:.2f} s"
        + ("" if spread["sd"] is None else f", SD {spread['sd']:.2f} s")
        + f", against an interval {hi - lo:.2f} s wide"
    )
    return [
        f"per session (out of fold, each decided by a rule chosen without it): "
        f"{'; '.join(shown)}{more}",
        f"between sessions: {between}. {out['caveat']}",
    ]


def _seconds(value: float | None) -> str:
    return "undefined" if value is None else f"{value:.2f} s"
