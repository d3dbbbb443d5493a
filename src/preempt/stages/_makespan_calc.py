"""The calculator subcommands of `preempt makespan`: read the input, print the answer.

The numbers come from `preempt.makespan` (`summary`, `decision`, `solver`, `derive`);
this module reads the YAML/JSON files (through `preempt.yamlio`: YAML 1.2 numbers) and
prints words or strict JSON, refusing (exit 2) a result with a number that is not finite.
The arguments are `preempt.stages.makespan`'s. Only NumPy is imported up front: SymPy
(derive, graph), SciPy and matplotlib (breakeven) and the YAML reader are imported by the
subcommand that uses them, so `reactive` and `preemptive` answer at once.
"""

from __future__ import annotations

import argparse
import json
import logging
import math
import sys
from collections.abc import Callable, Iterator, Mapping
from dataclasses import asdict
from pathlib import Path
from typing import Any

from preempt import outpaths
from preempt.columns import OUTCOMES
from preempt.makespan.decision import Observations, decide
from preempt.makespan.params import MakespanInputError, PreemptiveParams, ReactiveParams
from preempt.makespan.rates import UserRates
from preempt.makespan.rounding import shares_of
from preempt.makespan.summary import observed_summary, preemptive_summary, reactive_summary

log = logging.getLogger(__name__)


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
    from preempt.yamlio import DocumentError, load_file  # PyYAML: for the files only

    try:
        return load_file(path)
    except DocumentError as err:
        raise MakespanInputError(str(err)) from err


#: The keys of a counts file (`observed`, `decide`; docs/formats.md).
OBSERVATION_KEYS = ("counts", "times")


def _observations(path: Path) -> Observations:
    """A counts file: only `counts` and `times`, all six outcome counts (0 where none)."""
    raw = load_mapping(path)
    if isinstance(raw, Mapping):
        unknown = sorted(str(k) for k in raw if k not in OBSERVATION_KEYS)
        if unknown:
            raise MakespanInputError(
                f"{path}: unknown keys {unknown}; a counts file has {list(OBSERVATION_KEYS)}"
            )
        counts = raw.get("counts")
        if isinstance(counts, Mapping):
            given = {str(k).lower() for k in counts}
            missing = [f"counts.{o}" for o in OUTCOMES if o not in given]
            if missing:
                raise MakespanInputError(
                    f"{path}: {', '.join(missing)} missing; give all six outcome counts "
                    f"{list(OUTCOMES)} (0 where none was seen)"
                )
    return Observations.from_mapping(raw, str(path))


#: What each form is (key `use` of --json): which one to report, and when the other.
USE_DERIVED = (
    "use the derived form: the chain's expected makespan, one step per attempt (the "
    "paper's convention)"
)
USE_CONTINUOUS = (
    "use the continuous form instead when MTS, MTF and MTN are measured from the same "
    "attempts (then it is their measured mean makespan, by construction)"
)
#: The rule that chose the one recommended number (docs/makespan.md, "Two time models").
RULE_DERIVED = (
    "the derived form, one {step:g} s step per attempt: the paper's convention and this "
    "project's (decision 0007); with --same-attempts (MTS/MTF/MTN measured from the same "
    "attempts as the rates) the continuous form"
)
RULE_CONTINUOUS = (
    "the continuous form, as MTS/MTF/MTN are measured from the same attempts as the rates "
    "(--same-attempts): it is then their mean makespan by construction; the derived form "
    "adds the paper's {step:g} s per attempt"
)


def recommended(out: dict[str, Any], same_attempts: bool) -> dict[str, Any]:
    """The one number to report (`form` of the summary), the rule that chose it and, for a
    preemptive summary, its reactive baseline and the saving in the same form."""
    form = "continuous_s" if same_attempts else "derived_s"
    rule = RULE_CONTINUOUS if same_attempts else RULE_DERIVED
    rec: dict[str, Any] = {
        "form": form,
        "makespan_s": out[form],
        "rule": rule.format(step=out["step_s"]),
    }
    if "reactive_baseline" in out:
        base = out["reactive_baseline"][form]
        rec |= {"reactive_s": base, "saved_s": base - out[form]}
        rec["saved_pct"] = 100.0 * rec["saved_s"] / base
    return rec


def _words(out: dict[str, Any]) -> str:
    """A reactive or preemptive summary in words: the recommended number first, its rule."""
    rec = out["recommended"]
    if "regime" in out:
        title = f"Preemptive makespan: {rec['makespan_s']:.3f} s   <- recommended"
        title += f" (regime {out['regime']})"
        printed = "Eq. 1 as printed:              "
        why = "for comparison only: its denominator omits P_NCF"
    else:
        title = f"Reactive makespan: {rec['makespan_s']:.3f} s   <- recommended"
        printed = "Eq. 9 as printed:              "
        why = "equals the derived form"
    lines = [
        title,
        f"  rule: {rec['rule']}",
        f"  derived (step {out['step_s']:g} s per attempt): {out['derived_s']:.3f} s",
        f"  continuous time:                {out['continuous_s']:.3f} s",
        f"  {printed} {out['printed_s']:.3f} s   ({why})",
    ]
    if "monte_carlo_s" in out:
        lines.append(
            f"  Monte Carlo (continuous):       {out['monte_carlo_s']:.3f} "
            f"± {out['monte_carlo_se_s']:.3f} s"
        )
    lines.append(f"  expected attempts per episode:  {out['expected_attempts']:.3f}")
    if "reactive_baseline" in out:
        b = out["reactive_baseline"]
        verdict = "saves" if rec["saved_s"] > 0 else "does NOT save"
        lines += [
            f"Reactive baseline from the same inputs, same form: {rec['reactive_s']:.3f} s "
            f"(derived {b['derived_s']:.3f} s, continuous {b['continuous_s']:.3f} s)",
            f"Preemption {verdict} time: {rec['saved_s']:+.3f} s ({rec['saved_pct']:+.1f} %)",
        ]
    return "\n".join(lines)


def _with_use(out: dict[str, Any], same_attempts: bool) -> dict[str, Any]:
    """The summary plus `use` (which of its numbers to report, and when the other) and
    `recommended` (the one number, by the rule of `--same-attempts`)."""
    return {
        **out,
        "use": {"derived_s": USE_DERIVED, "continuous_s": USE_CONTINUOUS},
        "recommended": recommended(out, same_attempts),
    }


def _derive(args: argparse.Namespace) -> None:
    from preempt.makespan import derive  # SymPy

    forms = derive.forms()
    emit(forms, args.json, "\n\n".join(derive.as_text(name, f) for name, f in forms.items()))


def _reactive(args: argparse.Namespace) -> None:
    p = ReactiveParams(args.p_success, args.mts, args.mtf)
    summary = reactive_summary(p, args.simulate, args.seed, args.step_s)
    out = _with_use(summary, args.same_attempts)
    emit(out, args.json, _words(out))


JOINT_FLAGS = tuple(f"--p-{o}" for o in OUTCOMES)
RATE_FLAGS = ("--p-success", "--catch-rate", "--false-abort-rate")


def _given(args: argparse.Namespace, flags: tuple[str, ...]) -> list[str]:
    return [f for f in flags if getattr(args, f[2:].replace("-", "_"), None) is not None]


def _rescaled(outcome: str, rates: dict[str, float | None]) -> dict[str, float | None]:
    """Two rates of one outcome as `shares_of` leaves them (noted when rescaled); a missing
    one is left for `UserRates` to name."""
    if any(v is None for v in rates.values()):
        return rates
    shares, note = shares_of(outcome, rates)
    if note:
        log.warning("%s", note)
    return shares


def user_rates(args: argparse.Namespace) -> UserRates:
    """The rates form of the flags (`preempt.makespan.rates`), each rate checked; the two
    rates of one outcome that sum past 1 by rounding only (six digits pasted from a file)
    are rescaled, with a note that says so (`preempt.makespan.rounding`)."""
    undecided = 0.0 if args.undecided_rate is None else args.undecided_rate
    on_success, on_failure = args.undecided_success_rate, args.undecided_failure_rate
    success = {
        "false_abort_rate": args.false_abort_rate,
        "undecided_success_rate": undecided if on_success is None else on_success,
    }
    failure = {
        "catch_rate": args.catch_rate,
        "undecided_failure_rate": undecided if on_failure is None else on_failure,
    }
    return UserRates(
        args.p_success, **_rescaled("success", success), **_rescaled("failure", failure)
    )


def preemptive_params(args: argparse.Namespace) -> PreemptiveParams:
    """The preemptive inputs from EITHER the rates flags OR the six joint P_X flags."""
    joint, rates = _given(args, JOINT_FLAGS), _given(args, RATE_FLAGS)
    undecided = _given(
        args, ("--undecided-rate", "--undecided-success-rate", "--undecided-failure-rate")
    )
    if joint and (rates or undecided):
        raise MakespanInputError(
            f"give the classifier either as rates ({', '.join(rates + undecided)}) or as joint "
            f"probabilities ({', '.join(joint)}), not both"
        )
    if joint:
        missing = [f for f in JOINT_FLAGS if f not in joint]
        if missing:
            raise MakespanInputError(
                f"the joint form needs all six P_X: {' '.join(missing)} missing"
            )
        probs = (args.p_tp, args.p_fn, args.p_tn, args.p_fp, args.p_ncs, args.p_ncf)
        return PreemptiveParams(*probs, args.mts, args.mtf, args.mtn)
    missing = [f for f in RATE_FLAGS if f not in rates]
    if missing:
        raise MakespanInputError(
            f"give the classifier: {' '.join(missing)} missing "
            "(or the six joint --p-tp ... --p-ncf)"
        )
    return user_rates(args).joint(args.mts, args.mtf, args.mtn)


def _preemptive(args: argparse.Namespace) -> None:
    p = preemptive_params(args)
    summary = preemptive_summary(p, args.simulate, args.seed, args.step_s)
    out = _with_use(summary, args.same_attempts)
    emit(out, args.json, _words(out))


def _breakeven(args: argparse.Namespace) -> None:
    from preempt.makespan.breakeven import TaskPoint, break_even_all  # SciPy

    outpaths.check({"--plot": args.plot})
    point = TaskPoint(user_rates(args), args.mts, args.mtf, args.mtn)
    results = break_even_all(point, args.step_s)
    out: dict[str, Any] = {
        "inputs": {**asdict(point.rates), "mts_s": args.mts, "mtf_s": args.mtf, "mtn_s": args.mtn},
        "step_s": args.step_s,
        "saving_now_s": results[0].saving_now_s,
        "axes": {r.axis: r.as_dict() for r in results},
    }
    now = results[0].saving_now_s
    lines = [
        f"At your point preemption {'saves' if now > 0 else 'does NOT save'} {now:+.3f} s per "
        f"episode (derived makespans, step {args.step_s:g} s). Each axis alone, the others held:"
    ]
    for r in results:
        roots = ", ".join(f"{v:.4g}" for v in r.break_even) or "none in range"
        lines.append(f"  {r.axis} (now {r.value:.4g}): break-even {roots}; {r.verdict()}")
        lines.append(f"    (the axis: {r.meaning})")
    if args.plot is not None:
        from preempt.figures import breakeven as breakeven_figure  # matplotlib

        out["plot"] = str(breakeven_figure.draw(point, args.plot, args.step_s))
        lines.append(f"region plotted: {out['plot']}")
    emit(out, args.json, "\n".join(lines))


def _observed(args: argparse.Namespace) -> None:
    summary = observed_summary(_observations(args.file), args.simulate, args.seed, args.step_s)
    out = _with_use(summary, args.same_attempts)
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
    from preempt.makespan.solver import conditional_solution, solve  # SymPy, SciPy
    from preempt.makespan.spec import spec_from_mapping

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
    "breakeven": _breakeven,
    "observed": _observed,
    "decide": _decide,
    "graph": _graph,
}
