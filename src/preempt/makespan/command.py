"""Makespan of a trial-and-error task with and without a failure predictor.

Subcommands:
  derive      print the closed forms derived from the chains and compare with Eq. 9 / Eq. 1
  reactive    expected makespan of your own task without a predictor
  preemptive  expected makespan with a predictor that aborts on a negative classification
  observed    the same from observed outcome counts and mean times (YAML/JSON file)
  decide      posterior probability that preemption is faster, from observed counts
  graph       expected time to absorption of any small retry graph (YAML/JSON spec)
  stage       the DVC stage: derivation check, results fragment, Fig. 6 sweep table

Times are in seconds; probabilities are joint per attempt (count of X over all attempts).
Every value is checked: a number out of its range is refused with the range (exit 2), and
no result is printed that is not a finite number.
"""

from __future__ import annotations

import argparse
import json
import logging
import math
import sys
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

from preempt.makespan.params import (
    MAX_DRAWS,
    MAX_PRIOR_ALPHA,
    MAX_TIME_S,
    MakespanInputError,
    sci,
)

log = logging.getLogger(__name__)

#: The most Monte Carlo episodes the command runs (about a minute; memory stays flat).
MAX_EPISODES = 100_000_000
MAX_SEED = 2**63 - 1


def real(
    low: float, high: float, *, low_open: bool = False, high_open: bool = False
) -> Callable[[str], float]:
    """An argparse type: a finite number in the interval, else a message with the interval."""
    interval = f"{'(' if low_open else '['}{sci(low)}, {sci(high)}{')' if high_open else ']'}"

    def parse(text: str) -> float:
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"{text!r} is not a number; expected one in {interval}"
            ) from None
        above = low < v if low_open else low <= v
        below = v < high if high_open else v <= high
        if not (math.isfinite(v) and above and below):
            raise argparse.ArgumentTypeError(f"{text!r} is not a finite number in {interval}")
        return v

    return parse


def integer(low: int, high: int, *, zero_ok: bool = False) -> Callable[[str], int]:
    """An argparse type: an integer in [low, high] (or 0 with `zero_ok`); `1e6` is accepted."""
    allowed = f"an integer in [{low}, {sci(high)}]" + (" or 0" if zero_ok else "")

    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            try:
                f = float(text)
            except ValueError:
                f = math.nan
            if not f.is_integer():
                raise argparse.ArgumentTypeError(f"{text!r} is not {allowed}") from None
            v = int(f)
        if not (low <= v <= high or (zero_ok and v == 0)):
            raise argparse.ArgumentTypeError(f"{text!r} is not {allowed}")
        return v

    return parse


PROBABILITY = real(0.0, 1.0)
TIME = real(0.0, MAX_TIME_S, low_open=True)
STEP = real(0.0, MAX_TIME_S)
SEED = integer(0, MAX_SEED)


def _add_json(p: argparse.ArgumentParser) -> None:
    p.add_argument("--json", action="store_true", help="print the result as JSON")


def _add_task_times(p: argparse.ArgumentParser) -> None:
    """--mts and --mtf: the task's own timing, shared by both calculators."""
    within = f"in (0, {sci(MAX_TIME_S)}]"
    p.add_argument("--mts", type=TIME, required=True, help=f"mean time to success, s, {within}")
    p.add_argument("--mtf", type=TIME, required=True, help=f"mean time to failure, s, {within}")


def _add_seed_and_step(p: argparse.ArgumentParser, step_help: str) -> None:
    p.add_argument("--seed", type=SEED, default=0, help="seed, in [0, 2^63 - 1]")
    p.add_argument(
        "--step-s", type=STEP, default=1.0, help=f"{step_help}, s, in [0, {sci(MAX_TIME_S)}]"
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


def add_arguments(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest="makespan_command", metavar="SUBCOMMAND", required=True)
    fmt = argparse.ArgumentDefaultsHelpFormatter

    d = sub.add_parser(
        "derive",
        help="derive the closed forms and compare with the paper",
        description="Solve the chains of Fig. 3A/3B symbolically (fundamental "
        "matrix) and compare with Eq. 9 and Eq. 1 as printed.",
        formatter_class=fmt,
    )
    _add_json(d)

    r = sub.add_parser(
        "reactive",
        help="makespan without a predictor (Eq. 9)",
        description="Expected makespan of a task that retries after each "
        "failure until it succeeds.",
        formatter_class=fmt,
    )
    r.add_argument(
        "--p-success",
        type=real(0.0, 1.0, low_open=True),
        required=True,
        help="P(attempt succeeds), in (0, 1]",
    )
    _add_task_times(r)
    _add_sim(r)
    _add_json(r)

    p = sub.add_parser(
        "preemptive",
        help="makespan with a failure predictor (Eq. 1)",
        description="Expected makespan when attempts are aborted on a negative "
        "classification. The six P_X are joint per-attempt probabilities "
        "summing to 1.",
        formatter_class=fmt,
    )
    for name, what in (
        ("tp", "true positive"),
        ("fn", "false negative"),
        ("tn", "true negative"),
        ("fp", "false positive"),
        ("ncs", "non-classified success"),
        ("ncf", "non-classified failure"),
    ):
        p.add_argument(f"--p-{name}", type=PROBABILITY, required=True, help=f"P({what}), in [0, 1]")
    _add_task_times(p)
    p.add_argument(
        "--mtn",
        type=TIME,
        required=True,
        help=f"mean time to negative, s, in (0, {sci(MAX_TIME_S)}]",
    )
    _add_sim(p)
    _add_json(p)

    o = sub.add_parser(
        "observed",
        help="the calculator from observed counts (YAML/JSON)",
        description="FILE holds `counts: {tp, fn, tn, fp, ncs, ncf}` and "
        "`times: {mts_s, mtf_s, mtn_s}` (each a mean, or {mean, n}).",
        formatter_class=fmt,
    )
    o.add_argument("file", type=Path, help="YAML or JSON file of counts and mean times")
    _add_sim(o)
    _add_json(o)

    c = sub.add_parser(
        "decide",
        help="should we switch to preemption? (Bayesian)",
        description="Dirichlet posterior on the six outcomes, gamma posterior "
        "on each exponential mean time; P(preemption faster) and the saving.",
        formatter_class=fmt,
    )
    c.add_argument("file", type=Path, help="YAML or JSON file as for `observed`")
    unit = real(0.0, 1.0, low_open=True, high_open=True)
    c.add_argument(
        "--level", type=unit, default=0.95, help="recommend above this P(faster), in (0, 1)"
    )
    c.add_argument(
        "--credible-mass", type=unit, default=0.95, help="credible interval mass, in (0, 1)"
    )
    c.add_argument(
        "--prior-alpha",
        type=real(0.0, MAX_PRIOR_ALPHA, low_open=True),
        default=1.0,
        help=f"Dirichlet prior per outcome, in (0, {sci(MAX_PRIOR_ALPHA)}]",
    )
    c.add_argument(
        "--draws",
        type=integer(100, MAX_DRAWS),
        default=20_000,
        help=f"posterior draws, in [100, {sci(MAX_DRAWS)}]",
    )
    _add_seed_and_step(c, "time step per visit of Run")
    _add_json(c)

    g = sub.add_parser(
        "graph",
        help="time to absorption of any retry graph (YAML/JSON spec)",
        description="FILE: states [{name, dwell_s, absorbing}], edges [{src, "
        "dst, prob, kind}], start. See preempt.makespan.spec.",
        formatter_class=fmt,
    )
    g.add_argument("file", type=Path, help="YAML or JSON spec of the retry graph")
    g.add_argument(
        "--step-s",
        type=STEP,
        default=1.0,
        help=f"time step per zero-dwell visit, s, in [0, {sci(MAX_TIME_S)}]",
    )
    g.add_argument("--given", default=None, help="also condition on ending in this state")
    _add_json(g)

    s = sub.add_parser(
        "stage",
        help="DVC stage: derivation, results fragment, sweep table",
        description="Reads experiment statistics and params (makespan), writes "
        "the results fragment, a metrics JSON and the Fig. 6 sweep table.",
        formatter_class=fmt,
    )
    s.add_argument("--stats", type=Path, default=Path("metrics/experiment_stats.json"))
    s.add_argument("--params", type=Path, default=Path("params.yaml"))
    s.add_argument(
        "--operating-point",
        type=Path,
        default=None,
        help="predictor operating point JSON (detect stage); default: placeholder",
    )
    s.add_argument("--fragment", type=Path, default=Path("metrics/results/makespan.json"))
    s.add_argument("--metrics", type=Path, default=Path("metrics/makespan.json"))
    s.add_argument("--sweep", type=Path, default=Path("metrics/makespan_sweep.csv"))


def _emit(result: dict[str, Any], as_json: bool, words: str) -> None:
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


def run(args: argparse.Namespace) -> int:
    import numpy as np

    from preempt.config import ConfigError

    handlers = {
        "derive": _derive,
        "reactive": _reactive,
        "preemptive": _preemptive,
        "observed": _observed,
        "decide": _decide,
        "graph": _graph,
    }
    try:
        if args.makespan_command == "stage":
            return _stage(args)
        # An overflow is reported in words by `_emit` (or the library), not as numpy warnings.
        with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
            return handlers[args.makespan_command](args)
    except (MakespanInputError, ConfigError) as err:
        log.error("%s", err)
        return 2


def _derive(args: argparse.Namespace) -> int:
    import sympy as sp

    from preempt.makespan import derive

    comparisons = derive.derive_all()
    result = {
        cmp.name: {
            "derived": sp.sstr(cmp.derived),
            "continuous": sp.sstr(cmp.continuous),
            "printed": None if cmp.printed is None else sp.sstr(cmp.printed),
            "agrees_with_printed": cmp.agrees,
            "printed_minus_derived": None if cmp.difference is None else sp.sstr(cmp.difference),
        }
        for cmp in comparisons
    }
    _emit(result, args.json, "\n\n".join(derive.as_text(c) for c in comparisons))
    return 0


def reactive_report(p: Any, simulate_n: int = 0, seed: int = 0, step_s: float = 1.0) -> dict:
    """printed_s / derived_s / continuous_s (+ Monte Carlo) for reactive inputs."""
    from preempt.makespan import formulas, simulate

    out: dict[str, Any] = {
        "inputs": {"p_success": p.p_success, "mts_s": p.mts_s, "mtf_s": p.mtf_s},
        "printed_s": formulas.eq9_printed_for(p),
        "derived_s": formulas.reactive_makespan(p, step_s),
        "continuous_s": formulas.reactive_makespan(p, 0.0),
        "step_s": step_s,
        "expected_attempts": 1.0 / p.p_success,
    }
    if simulate_n:
        mc = simulate.simulate_reactive(p, simulate_n, seed=seed)
        out["monte_carlo_s"], out["monte_carlo_se_s"] = mc.mean_s, mc.se_s
    return out


def preemptive_report(p: Any, simulate_n: int = 0, seed: int = 0, step_s: float = 1.0) -> dict:
    """The preemptive makespan in every form, its reactive baseline, and the saving."""
    from preempt.makespan import formulas, simulate
    from preempt.makespan.chains import regime_of

    out: dict[str, Any] = {
        "inputs": p.as_dict(),
        "regime": regime_of(p.mts_s, p.mtf_s, p.mtn_s).value,
        "printed_s": formulas.eq1_printed_for(p),
        "derived_s": formulas.preemptive_makespan(p, step_s),
        "continuous_s": formulas.preemptive_makespan(p, 0.0),
        "step_s": step_s,
        "expected_attempts": formulas.expected_attempts_preemptive(p),
    }
    if simulate_n:
        mc = simulate.simulate_preemptive(p, simulate_n, seed=seed)
        out["monte_carlo_s"], out["monte_carlo_se_s"] = mc.mean_s, mc.se_s
    base = reactive_report(p.reactive(), simulate_n, seed + 1, step_s)
    out["reactive_baseline"] = base
    out["saved_s"] = base["derived_s"] - out["derived_s"]
    out["saved_continuous_s"] = base["continuous_s"] - out["continuous_s"]
    out["saved_pct"] = 100.0 * out["saved_s"] / base["derived_s"]
    out["preemption_saves_time"] = out["saved_s"] > 0
    return out


def _words(out: dict[str, Any]) -> str:
    lines = []
    if "regime" in out:
        lines.append(f"Preemptive makespan (regime {out['regime']}):")
    else:
        lines.append("Reactive makespan:")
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


def _reactive(args: argparse.Namespace) -> int:
    from preempt.makespan.params import ReactiveParams

    p = ReactiveParams(args.p_success, args.mts, args.mtf)
    out = reactive_report(p, args.simulate, args.seed, args.step_s)
    _emit(out, args.json, _words(out))
    return 0


def _preemptive(args: argparse.Namespace) -> int:
    from preempt.makespan.params import PreemptiveParams

    p = PreemptiveParams(
        args.p_tp,
        args.p_fn,
        args.p_tn,
        args.p_fp,
        args.p_ncs,
        args.p_ncf,
        args.mts,
        args.mtf,
        args.mtn,
    )
    out = preemptive_report(p, args.simulate, args.seed, args.step_s)
    _emit(out, args.json, _words(out))
    return 0


def load_mapping(path: Path) -> Any:
    """Parse a YAML or JSON file (numbers as YAML 1.2 reads them), naming the file on errors."""
    from preempt.yamlio import DocumentError, load_file

    try:
        return load_file(path)
    except DocumentError as err:
        raise MakespanInputError(str(err)) from err


def _observations(path: Path) -> Any:
    from preempt.makespan.decision import Observations

    return Observations.from_mapping(load_mapping(path), str(path))


def _observed(args: argparse.Namespace) -> int:
    from preempt.makespan.params import OUTCOMES, PreemptiveParams

    obs = _observations(args.file)
    counts = obs.count_vector()
    total = counts.sum()
    probs = {f"p_{o}": float(c / total) for o, c in zip(OUTCOMES, counts, strict=True)}
    p = PreemptiveParams(**probs, mts_s=obs.mts.mean_s, mtf_s=obs.mtf.mean_s, mtn_s=obs.mtn.mean_s)
    out = preemptive_report(p, args.simulate, args.seed, args.step_s)
    out["attempts_observed"] = int(total)
    _emit(out, args.json, f"From {int(total)} observed attempts in {args.file}:\n" + _words(out))
    return 0


def _decide(args: argparse.Namespace) -> int:
    from dataclasses import asdict

    from preempt.makespan.decision import decide

    d = decide(
        _observations(args.file),
        draws=args.draws,
        seed=args.seed,
        level=args.level,
        credible_mass=args.credible_mass,
        prior_alpha=args.prior_alpha,
        step_s=args.step_s,
    )
    out = asdict(d)
    lo, hi = d.saving_interval_s
    verdict = "SWITCH to preemption" if d.recommend_preemption else "stay reactive"
    words = (
        f"P(preemption is faster) = {d.p_preemption_faster:.3f}\n"
        f"expected saving = {d.expected_saving_s:+.2f} s "
        f"({100 * d.credible_mass:.0f} % credible interval {lo:+.2f} .. {hi:+.2f} s)\n"
        f"recommendation (level {d.level:g}): {verdict}"
    )
    _emit(out, args.json, words)
    return 0


def _graph(args: argparse.Namespace) -> int:
    from preempt.makespan.solver import conditional_solution, solve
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
    _emit(out, args.json, "\n".join(words))
    return 0


def _stage(args: argparse.Namespace) -> int:
    from preempt.config import load_params, section
    from preempt.makespan.stage import run_stage

    cfg = section(load_params(args.params), "makespan")
    numbers = run_stage(
        args.stats, cfg, args.fragment, args.metrics, args.sweep, args.operating_point
    )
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
        args.fragment,
        args.metrics,
        args.sweep,
    )
    return 0
