"""Stage `experiment_stats`: the paper's experimental numbers, which need no classifier.

From the attempt table of the store: the training set's failure rate; the reactive
experiment's p_F, p_S, MTS and MTF; the makespan of each verification experiment's 120
episodes (mean and SD); the saving of the preemptive policy; the Kruskal–Wallis test on
makespans after removing single-attempt episodes; bootstrap 95 % intervals and a
Mann–Whitney cross-check.

The paper does not state its conventions, so every alternative is computed and the table
says which one reproduces each printed number:
- time: an attempt's duration from its timestamps (last minus first) or from its sample
  count times the nominal 20 ms period (`stats.time_source`);
- spread: sample (ddof 1) or population (ddof 0) standard deviation (`stats.sd_ddof`);
- the test: on all episodes or without single-attempt episodes (the paper's text says the
  latter).
"""

from __future__ import annotations

import argparse
import logging
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from scipy import stats as sps

from preempt import config, io
from preempt.data.episodes import TIME_SOURCES, attempt_durations, group_episodes
from preempt.paths import PARAMS_FILE, RESULTS_FRAGMENT_DIR, STORE_DIR
from preempt.results import Fragment, Row

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class Interval:
    """A point estimate with a two-sided bootstrap percentile interval."""

    value: float
    low: float
    high: float


def bootstrap_means(x: np.ndarray, resamples: int, rng: np.random.Generator) -> np.ndarray:
    """Bootstrap draws of the mean, vectorised (one index matrix, no Python loop)."""
    idx = rng.integers(0, len(x), size=(resamples, len(x)))
    return x[idx].mean(axis=1)


def _interval(point: float, draws: np.ndarray, confidence: float) -> Interval:
    alpha = (1.0 - confidence) / 2.0
    low, high = np.quantile(draws, [alpha, 1.0 - alpha])
    return Interval(float(point), float(low), float(high))


@dataclass(frozen=True)
class ExperimentSummary:
    """Attempt and episode statistics of one verification experiment."""

    attempts: int
    successes: int
    failures: int
    p_success: float
    p_fail: float
    mts_s: float
    mtf_s: float
    episodes: int
    trailing_failures: int
    multi_attempt_episodes: int
    makespan_mean_s: float
    makespan_sd_s: float


def summarise(
    attempts: pd.DataFrame, time_source: str, sample_period_s: float, ddof: int
) -> tuple[ExperimentSummary, pd.DataFrame]:
    """Statistics of one experiment's attempts and episodes (its bootstrap comes after)."""
    grouped = group_episodes(attempts, time_source, sample_period_s)
    episodes = grouped.table
    success = attempts["success"].to_numpy(bool)
    secs = attempt_durations(attempts, time_source, sample_period_s)
    makespans = episodes["makespan_s"].to_numpy(float)
    summary = ExperimentSummary(
        attempts=len(attempts),
        successes=int(success.sum()),
        failures=int((~success).sum()),
        p_success=float(success.mean()),
        p_fail=float(1.0 - success.mean()),
        mts_s=float(secs[success].mean()),
        mtf_s=float(secs[~success].mean()),
        episodes=len(episodes),
        trailing_failures=len(grouped.trailing),
        multi_attempt_episodes=int((episodes["n_attempts"] > 1).sum()),
        makespan_mean_s=float(makespans.mean()),
        makespan_sd_s=float(makespans.std(ddof=ddof)),
    )
    return summary, episodes


def kruskal_wallis(a: np.ndarray, b: np.ndarray) -> dict[str, float]:
    """Kruskal–Wallis H test of two samples (SciPy, as the paper cites)."""
    h, p = sps.kruskal(a, b)
    return {"h": float(h), "p": float(p), "n_a": len(a), "n_b": len(b)}


def mann_whitney(a: np.ndarray, b: np.ndarray) -> dict[str, float]:
    """Two-sided Mann–Whitney U test, the usual cross-check of a two-sample Kruskal–Wallis."""
    u, p = sps.mannwhitneyu(a, b, alternative="two-sided")
    return {"u": float(u), "p": float(p), "n_a": len(a), "n_b": len(b)}


def _multi(episodes: pd.DataFrame) -> np.ndarray:
    """Makespans without single-attempt episodes (identical behaviour under both policies)."""
    return episodes.loc[episodes["n_attempts"] > 1, "makespan_s"].to_numpy(float)


def compute(
    attempts: pd.DataFrame,
    sample_period_s: float,
    time_source: str,
    ddof: int,
    resamples: int,
    confidence: float,
    seed: int,
) -> dict[str, Any]:
    """Every experimental statistic under the chosen conventions, plus the alternatives."""
    if time_source not in TIME_SOURCES:
        raise config.ConfigError(
            f"stats.time_source: {time_source!r} is not one of {', '.join(TIME_SOURCES)}"
        )
    by_exp = dict(tuple(attempts.groupby("experiment", sort=False)))
    for key in ("training", "reactive", "preemptive"):
        if key not in by_exp:
            raise ValueError(f"store has no attempts of experiment {key!r}")
    training = by_exp["training"]
    out: dict[str, Any] = {
        "conventions": {"time_source": time_source, "sd_ddof": ddof, "confidence": confidence},
        "training": {
            "attempts": len(training),
            "failures": int((~training["success"]).sum()),
            "failure_rate": float(1.0 - training["success"].mean()),
        },
    }
    rng = np.random.default_rng(seed)
    episodes: dict[str, pd.DataFrame] = {}
    draws: dict[str, np.ndarray] = {}
    for key in ("reactive", "preemptive"):
        exp = by_exp[key]
        summary, episodes[key] = summarise(exp, time_source, sample_period_s, ddof)
        draws[key] = bootstrap_means(episodes[key]["makespan_s"].to_numpy(float), resamples, rng)
        ci = _interval(summary.makespan_mean_s, draws[key], confidence)
        out[key] = asdict(summary) | {"makespan_mean_ci_s": [ci.low, ci.high]}
    mean_r, mean_p = out["reactive"]["makespan_mean_s"], out["preemptive"]["makespan_mean_s"]
    saving = _interval(
        100.0 * (1.0 - mean_p / mean_r),
        100.0 * (1.0 - draws["preemptive"] / draws["reactive"]),
        confidence,
    )
    out["savings_pct"] = saving.value
    out["savings_ci_pct"] = [saving.low, saving.high]
    r_multi, p_multi = _multi(episodes["reactive"]), _multi(episodes["preemptive"])
    out["kruskal_wallis"] = kruskal_wallis(r_multi, p_multi)
    out["mann_whitney"] = mann_whitney(r_multi, p_multi)
    out["kruskal_wallis_all_episodes"] = kruskal_wallis(
        episodes["reactive"]["makespan_s"].to_numpy(float),
        episodes["preemptive"]["makespan_s"].to_numpy(float),
    )
    out["alternatives"] = alternatives(by_exp, sample_period_s)
    # The logged sample period, from the timestamps: the paper's 20 ms is nominal.
    period = attempts["duration_s"] / (attempts["n_samples"] - 1)
    out["sample_period_measured_ms"] = {
        "median": float(1e3 * period.median()),
        "mean": float(1e3 * period.mean()),
        "min": float(1e3 * period.min()),
        "max": float(1e3 * period.max()),
    }
    return out


def alternatives(by_exp: dict[str, pd.DataFrame], sample_period_s: float) -> list[dict[str, Any]]:
    """The printed numbers under every combination of the unstated conventions."""
    rows = []
    for source in TIME_SOURCES:
        eps = {
            k: group_episodes(by_exp[k], source, sample_period_s).table
            for k in ("reactive", "preemptive")
        }
        mk = {k: e["makespan_s"].to_numpy(float) for k, e in eps.items()}
        for ddof in (0, 1):
            rows.append(
                {
                    "time_source": source,
                    "sd_ddof": ddof,
                    "reactive_mean_s": float(mk["reactive"].mean()),
                    "reactive_sd_s": float(mk["reactive"].std(ddof=ddof)),
                    "preemptive_mean_s": float(mk["preemptive"].mean()),
                    "preemptive_sd_s": float(mk["preemptive"].std(ddof=ddof)),
                    "kruskal_p_multi_attempt": kruskal_wallis(
                        _multi(eps["reactive"]), _multi(eps["preemptive"])
                    )["p"],
                    "kruskal_p_all_episodes": kruskal_wallis(mk["reactive"], mk["preemptive"])["p"],
                }
            )
    return rows


def _alt(out: dict[str, Any], field: str) -> str:
    """'samples, ddof 0: 101.56; ...' for one quantity across the convention alternatives.

    A mean does not depend on the SD convention, so it is listed once per time source.
    """
    seen: dict[str, str] = {}
    for a in out["alternatives"]:
        label = (
            a["time_source"]
            if field.endswith("mean_s")
            else (f"{a['time_source']}, ddof {a['sd_ddof']}")
        )
        seen.setdefault(label, f"{label}: {a[field]:.2f}")
    return "; ".join(seen.values())


def _same_mantissa(a: float, b: float) -> bool:
    """True when a and b print alike to 3 significant digits apart from the exponent."""
    return f"{a:.2e}".split("e")[0] == f"{b:.2e}".split("e")[0]


def fragment(out: dict[str, Any]) -> Fragment:
    """The results rows of this stage, with notes computed from the numbers."""
    from preempt.paper import printed

    conv = out["conventions"]
    timing = (
        f"attempt time from {conv['time_source']} "
        f"({'sample count x 20 ms' if conv['time_source'] == 'samples' else 'last - first'})"
    )
    how = f"{timing}, {'population' if conv['sd_ddof'] == 0 else 'sample'} SD"
    r, p = out["reactive"], out["preemptive"]
    kw, mw = out["kruskal_wallis"], out["mann_whitney"]
    swapped = abs(printed("reactive_p_fail") - r["p_success"]) < 5e-4
    swap_note = (
        f"{r['failures']} failures and {r['successes']} successes in {r['attempts']} attempts; "
        + (
            "the paper's p_F and p_S are swapped (its p_F is the success fraction)"
            if swapped
            else "counted from the files' labels"
        )
    )
    kw_note = (
        f"Kruskal-Wallis on {kw['n_a']} reactive and {kw['n_b']} preemptive episodes with more "
        f"than one attempt (H = {kw['h']:.2f}); Mann-Whitney cross-check p = {mw['p']:.3g}; "
        f"on all episodes p = {out['kruskal_wallis_all_episodes']['p']:.3g}"
    )
    if _same_mantissa(kw["p"], printed("kruskal_wallis_p")):
        kw_note += (
            "; the mantissa matches the paper's, the exponent differs by "
            f"{round(np.log10(printed('kruskal_wallis_p') / kw['p']))}: most likely a typo "
            "in the paper (the same sentence has a doubled 'x')"
        )
    abstract = printed("abstract_preemptive_makespan_s")
    hits = [a for a in out["alternatives"] if round(a["preemptive_mean_s"]) == abstract]
    abstract_note = f"; the abstract's {abstract:.0f} s is " + (
        "reproduced by " + ", ".join(a["time_source"] for a in hits)
        if hits
        else "reproduced by no convention (the results section's own number is used)"
    )
    mean_note = f"{how}; mean over {{n}} episodes, 95 % bootstrap CI [{{lo:.1f}}, {{hi:.1f}}]; "
    rows = [
        Row(
            "training_failure_rate",
            "training set failure rate",
            printed("training_failure_rate"),
            out["training"]["failure_rate"],
            "",
            f"{out['training']['failures']} of {out['training']['attempts']} attempts labelled 0",
        ),
        Row(
            "reactive_p_fail",
            "reactive p_F",
            printed("reactive_p_fail"),
            r["p_fail"],
            "",
            swap_note,
        ),
        Row(
            "reactive_p_success",
            "reactive p_S",
            printed("reactive_p_success"),
            r["p_success"],
            "",
            swap_note,
        ),
        Row(
            "reactive_mts_s",
            "reactive mean time to success (MTS)",
            None,
            r["mts_s"],
            "s",
            f"{timing}; the paper gives MTS only in Fig. 2D, whose image is not in the source",
        ),
        Row(
            "reactive_mtf_s",
            "reactive mean time to failure (MTF)",
            None,
            r["mtf_s"],
            "s",
            f"{timing}; the paper gives MTF only in Fig. 2D, whose image is not in the source",
        ),
        Row(
            "reactive_makespan_mean_s",
            "reactive mean makespan",
            printed("reactive_makespan_mean_s"),
            r["makespan_mean_s"],
            "s",
            mean_note.format(
                n=r["episodes"], lo=r["makespan_mean_ci_s"][0], hi=r["makespan_mean_ci_s"][1]
            )
            + "other conventions: "
            + _alt(out, "reactive_mean_s"),
        ),
        Row(
            "reactive_makespan_sd_s",
            "reactive makespan SD",
            printed("reactive_makespan_sd_s"),
            r["makespan_sd_s"],
            "s",
            f"{how}; other conventions: " + _alt(out, "reactive_sd_s"),
        ),
        Row(
            "preemptive_makespan_mean_s",
            "preemptive mean makespan",
            printed("preemptive_makespan_mean_s"),
            p["makespan_mean_s"],
            "s",
            mean_note.format(
                n=p["episodes"], lo=p["makespan_mean_ci_s"][0], hi=p["makespan_mean_ci_s"][1]
            )
            + "other conventions: "
            + _alt(out, "preemptive_mean_s")
            + abstract_note,
        ),
        Row(
            "preemptive_makespan_sd_s",
            "preemptive makespan SD",
            printed("preemptive_makespan_sd_s"),
            p["makespan_sd_s"],
            "s",
            f"{how}; other conventions: " + _alt(out, "preemptive_sd_s"),
        ),
        Row(
            "makespan_savings_pct",
            "mean makespan saved by preemption",
            printed("makespan_savings_pct"),
            out["savings_pct"],
            "%",
            f"1 - preemptive/reactive mean; 95 % bootstrap CI "
            f"[{out['savings_ci_pct'][0]:.1f}, {out['savings_ci_pct'][1]:.1f}] %"
            + (
                " (it includes 0: the difference of means alone is not significant at this "
                f"level; compare the rank test, Kruskal-Wallis p = {kw['p']:.3g})"
                if out["savings_ci_pct"][0] < 0 < out["savings_ci_pct"][1]
                else ""
            ),
        ),
        *(
            Row(
                f"{key}_episodes",
                f"{key} episodes (one success each)",
                printed("episodes_per_experiment"),
                out[key]["episodes"],
                "count",
                f"{out[key]['attempts']} attempts in {out[key]['episodes']} episodes",
            )
            for key in ("reactive", "preemptive")
        ),
        Row(
            "abstract_reactive_makespan_s",
            "reactive mean makespan as the abstract gives it",
            printed("abstract_reactive_makespan_s"),
            r["makespan_mean_s"],
            "s",
            "the abstract rounds the results section's 101.6 s down",
        ),
        Row(
            "abstract_preemptive_makespan_s",
            "preemptive mean makespan as the abstract gives it",
            printed("abstract_preemptive_makespan_s"),
            p["makespan_mean_s"],
            "s",
            abstract_note.removeprefix("; "),
        ),
        Row(
            "sample_period_ms",
            "F/T sample period (median over attempts)",
            printed("sample_period_ms"),
            out["sample_period_measured_ms"]["median"],
            "ms",
            "duration / (samples - 1) from the timestamps: mean "
            f"{out['sample_period_measured_ms']['mean']:.2f} ms, range "
            f"{out['sample_period_measured_ms']['min']:.2f}-"
            f"{out['sample_period_measured_ms']['max']:.2f} ms; attempt times use "
            "the nominal 20 ms (stats.time_source: samples)",
        ),
        Row(
            "kruskal_wallis_p",
            "Kruskal-Wallis p, reactive vs preemptive makespans",
            printed("kruskal_wallis_p"),
            kw["p"],
            "",
            kw_note,
        ),
    ]
    return Fragment(rows=rows)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--store", type=Path, default=STORE_DIR, help="the store")
    parser.add_argument("--params", type=Path, default=PARAMS_FILE)
    parser.add_argument(
        "--out", type=Path, default=Path("metrics/experiment_stats.json"), help="statistics"
    )
    parser.add_argument(
        "--results",
        type=Path,
        default=RESULTS_FRAGMENT_DIR / "experiment_stats.json",
        help="this stage's results fragment",
    )


def run(args: argparse.Namespace) -> int:
    from preempt.data.store import Store

    params = config.load_params(args.params)
    st = config.section(params, "stats")
    out = compute(
        Store.load(args.store).attempts,
        sample_period_s=float(config.section(params, "data", "sample_period_s")),
        time_source=st["time_source"],
        ddof=int(st["sd_ddof"]),
        resamples=int(st["bootstrap_resamples"]),
        confidence=float(st["confidence"]),
        seed=int(config.section(params, "seed")),
    )
    io.write_json(args.out, out)
    fragment(out).write(args.results)
    r, p = out["reactive"], out["preemptive"]
    log.info(
        "reactive %.1f ± %.1f s, preemptive %.1f ± %.1f s over %d/%d episodes; saving %.1f %%; "
        "Kruskal-Wallis p = %.3g",
        r["makespan_mean_s"],
        r["makespan_sd_s"],
        p["makespan_mean_s"],
        p["makespan_sd_s"],
        r["episodes"],
        p["episodes"],
        out["savings_pct"],
        out["kruskal_wallis"]["p"],
    )
    return 0
