"""The calculator subcommands of `preempt makespan`: read the input, print the answer.

The numbers come from `preempt.makespan` (`summary`, `decision`, `solver`, `derive`);
this module reads the YAML/JSON files (through `preempt.yamlio`: YAML 1.2 numbers) and
prints words or strict JSON, refusing (exit 2) a result with a number that is not finite.
The arguments are `preempt.stages.makespan`'s.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Callable, Iterator
from dataclasses import asdict
from pathlib import Path
from typing import Any

from preempt.makespan import derive
from preempt.makespan.decision import Observations, decide
from preempt.makespan.params import MakespanInputError, PreemptiveParams, ReactiveParams
from preempt.makespan.solver import conditional_solution, solve
from preempt.makespan.spec import spec_from_mapping
from preempt.makespan.summary import observed_summary, preemptive_summary, reactive_summary
from preempt.yamlio import DocumentError, load_file


def emit(result: dict[str, Any], as_json: bool, words: str) -> None:
    """Print the result, or refuse (exit 2) if any number in it is not finite."""
    for key, value in _numbers(result):
        if not math.isfinite(value):
            raise MakespanInputError(
                f"the result {key} = {value} is not a finite number: the inputs are beyond "
                "double precision (a success probability this close to 0 makes a formula "
                "overflow, or divide by a difference that rounds to 0); nothing is printed"
            )
    sys.stdout.write((json.dumps(result, indent=2, allow_nan=False) if as_json else words) + "\n")


def _numbers(value: Any, key: str = "") -> Iterator[tuple[str, float]]:
    """Every float in a nested result, with its dotted key."""
    if isinstance(value, dict):
        for k, v in value.items():
            yield from _numbers(v, f"{key}.{k}" if key else str(k))
    elif isinstance(value, list | tuple):
        for i, v in enumerate(value):
            yield from _numbers(v, f"{key}[{i}]")
    elif isinstance(value, float):
        yield key, value


def load_mapping(path: Path) -> Any:
    """Parse a YAML or JSON file (numbers as YAML 1.2 reads them), naming the file on errors."""
    try:
        return load_file(path)
    except DocumentError as err:
        raise MakespanInputError(str(err)) from err


def _observations(path: Path) -> Observations:
    return Observations.from_mapping(load_mapping(path), str(path))


def _words(out: dict[str, Any]) -> str:
    """A reactive or preemptive summary in words."""
    if "regime" in out:
        lines = [f"Preemptive makespan (regime {out['regime']}):"]
    else:
        lines = ["Reactive makespan:"]
    lines += [
        f"  as printed in the paper:        {out['printed_s']:.3f} s",
        f"  derived (step {out['step_s']:g} s per attempt): {out['derived_s']:.3f} s",
        f"  continuous time:                {out['continuous_s']:.3f} s",
    ]
    if "monte_carlo_s" in out:
        lines.append(
            f"  Monte Carlo (continuous):       {out['monte_carlo_s']:.3f} "
            f"± {out['monte_carlo_se_s']:.3f} s"
        )
    lines.append(f"  expected attempts per episode:  {out['expected_attempts']:.3f}")
    if "reactive_baseline" in out:
        b = out["reactive_baseline"]
        verdict = "saves" if out["preemption_saves_time"] else "does NOT save"
        lines += [
            f"Reactive baseline from the same inputs: derived {b['derived_s']:.3f} s, "
            f"continuous {b['continuous_s']:.3f} s",
            f"Preemption {verdict} time: {out['saved_s']:+.3f} s ({out['saved_pct']:+.1f} %)",
        ]
    return "\n".join(lines)


def _derive(args: argparse.Namespace) -> None:
    forms = derive.forms()
    emit(forms, args.json, "\n\n".join(derive.as_text(name, f) for name, f in forms.items()))


def _reactive(args: argparse.Namespace) -> None:
    p = ReactiveParams(args.p_success, args.mts, args.mtf)
    out = reactive_summary(p, args.simulate, args.seed, args.step_s)
    emit(out, args.json, _words(out))


def _preemptive(args: argparse.Namespace) -> None:
    probs = (args.p_tp, args.p_fn, args.p_tn, args.p_fp, args.p_ncs, args.p_ncf)
    p = PreemptiveParams(*probs, args.mts, args.mtf, args.mtn)
    out = preemptive_summary(p, args.simulate, args.seed, args.step_s)
    emit(out, args.json, _words(out))


def _observed(args: argparse.Namespace) -> None:
    out = observed_summary(_observations(args.file), args.simulate, args.seed, args.step_s)
    head = f"From {out['attempts_observed']} observed attempts in {args.file}:\n"
    emit(out, args.json, head + _words(out))


def _decide(args: argparse.Namespace) -> None:
    d = decide(
        _observations(args.file),
        draws=args.draws,
        seed=args.seed,
        level=args.level,
        credible_mass=args.credible_mass,
        prior_alpha=args.prior_alpha,
        step_s=args.step_s,
    )
    lo, hi = d.saving_interval_s
    verdict = "SWITCH to preemption" if d.recommend_preemption else "stay reactive"
    words = (
        f"P(preemption is faster) = {d.p_preemption_faster:.3f}\n"
        f"expected saving = {d.expected_saving_s:+.2f} s "
        f"({100 * d.credible_mass:.0f} % credible interval {lo:+.2f} .. {hi:+.2f} s)\n"
        f"recommendation (level {d.level:g}): {verdict}"
    )
    emit(asdict(d), args.json, words)


def _graph(args: argparse.Namespace) -> None:
    spec = spec_from_mapping(load_mapping(args.file), str(args.file))
    sol = solve(spec, args.step_s)
    out: dict[str, Any] = {
        "name": spec.name,
        "absorption": sol.absorption,
        "time_to_absorption_discrete_s": sol.discrete_s,
        "time_to_absorption_continuous_s": sol.continuous_s,
        "expected_visits": dict(zip(sol.transient, map(float, sol.visits), strict=True)),
        "step_s": args.step_s,
    }
    words = [
        f"{spec.name}: expected time to absorption {sol.discrete_s:.3f} s (discrete, step "
        f"{args.step_s:g} s), {sol.continuous_s:.3f} s (continuous)",
        "absorption probabilities: " + ", ".join(f"{k} {v:.4f}" for k, v in sol.absorption.items()),
    ]
    if args.given:
        cond = conditional_solution(spec, args.given, args.step_s)
        out["given"] = {
            "state": args.given,
            "discrete_s": cond.discrete_s,
            "continuous_s": cond.continuous_s,
        }
        words.append(
            f"given the episode ends in {args.given}: {cond.discrete_s:.3f} s (discrete), "
            f"{cond.continuous_s:.3f} s (continuous)"
        )
    emit(out, args.json, "\n".join(words))


#: subcommand -> the function that answers it
CALCULATORS: dict[str, Callable[[argparse.Namespace], None]] = {
    "derive": _derive,
    "reactive": _reactive,
    "preemptive": _preemptive,
    "observed": _observed,
    "decide": _decide,
    "graph": _graph,
}
