"""Results rows of stage `experiment_stats`: the experiment's numbers against the paper's.

Reads the stage's metrics (`metrics["experiment_stats"]`, the parsed
`metrics/experiment_stats.json`) and `params` (the nominal sample period). Each note says
which convention gave the number and, where the paper differs, why: the swapped p_F/p_S,
the Kruskal–Wallis exponent, the abstract's 81 s that no convention gives.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from preempt import config
from preempt.paper import printed
from preempt.report.rows import Fragment, Row

#: the metrics key this section reads (the report stage's `--input KEY=PATH`)
KEY = "experiment_stats"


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


def _timing(out: dict[str, Any], period_ms: str) -> str:
    """Where an attempt's time came from, e.g. 'attempt time from samples (...)'."""
    source = out["conventions"]["time_source"]
    how = f"sample count x {period_ms} ms" if source == "samples" else "last - first"
    return f"attempt time from {source} ({how})"


def _how(out: dict[str, Any], timing: str) -> str:
    """The time source and the SD convention, the prefix of every makespan note."""
    spread = "population" if out["conventions"]["sd_ddof"] == 0 else "sample"
    return f"{timing}, {spread} SD"


def _swap_note(r: dict[str, Any]) -> str:
    """The reactive counts, and whether the paper's p_F is in fact the success fraction."""
    swapped = abs(printed("reactive_p_fail") - r["p_success"]) < 5e-4
    return (
        f"{r['failures']} failures and {r['successes']} successes in {r['attempts']} attempts; "
        + (
            "the paper's p_F and p_S are swapped (its p_F is the success fraction)"
            if swapped
            else "counted from the files' labels"
        )
    )


def _kw_note(out: dict[str, Any]) -> str:
    """The test's sample, its cross-checks, and the paper's exponent where it is off."""
    kw, mw = out["kruskal_wallis"], out["mann_whitney"]
    note = (
        f"Kruskal-Wallis on {kw['n_a']} reactive and {kw['n_b']} preemptive episodes with more "
        f"than one attempt (H = {kw['h']:.2f}); Mann-Whitney cross-check p = {mw['p']:.3g}; "
        f"on all episodes p = {out['kruskal_wallis_all_episodes']['p']:.3g}"
    )
    if _same_mantissa(kw["p"], printed("kruskal_wallis_p")):
        note += (
            "; the mantissa matches the paper's, the exponent differs by "
            f"{round(np.log10(printed('kruskal_wallis_p') / kw['p']))}: most likely a typo "
            "in the paper (the same sentence has a doubled 'x')"
        )
    return note


def _abstract_note(out: dict[str, Any]) -> str:
    """Which time source, if any, gives the abstract's preemptive makespan ('; ...')."""
    abstract = printed("abstract_preemptive_makespan_s")
    # a mean does not depend on the SD convention: name each time source once
    means = {a["time_source"]: a["preemptive_mean_s"] for a in out["alternatives"]}
    hits = [source for source, mean in means.items() if round(mean) == abstract]
    return f"; the abstract's {abstract:.0f} s is " + (
        "reproduced by " + ", ".join(hits)
        if hits
        else "reproduced by no convention (the results section's own number is used)"
    )


def _mean_note(how: str, summary: dict[str, Any]) -> str:
    lo, hi = summary["makespan_mean_ci_s"]
    return (
        f"{how}; mean over {summary['episodes']} episodes, 95 % bootstrap CI [{lo:.1f}, {hi:.1f}]; "
    )


def _rate_rows(out: dict[str, Any]) -> list[Row]:
    training, r = out["training"], out["reactive"]
    swap_note = _swap_note(r)
    return [
        Row(
            "training_failure_rate",
            "training set failure rate",
            printed("training_failure_rate"),
            training["failure_rate"],
            "",
            f"{training['failures']} of {training['attempts']} attempts labelled 0",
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
    ]


def _time_rows(out: dict[str, Any], timing: str) -> list[Row]:
    """MTS and MTF, which the paper gives only in a figure whose image is missing."""
    note = f"{timing}; the paper gives {{}} only in Fig. 2D, whose image is not in the source"
    return [
        Row(
            f"reactive_{key}_s",
            f"reactive mean time to {word} ({key.upper()})",
            None,
            out["reactive"][f"{key}_s"],
            "s",
            note.format(key.upper()),
        )
        for key, word in (("mts", "success"), ("mtf", "failure"))
    ]


def _makespan_rows(out: dict[str, Any], how: str) -> list[Row]:
    """Mean and SD of each policy's makespans, with the other conventions' values."""
    rows = []
    for key in ("reactive", "preemptive"):
        summary = out[key]
        extra = _abstract_note(out) if key == "preemptive" else ""
        rows += [
            Row(
                f"{key}_makespan_mean_s",
                f"{key} mean makespan",
                printed(f"{key}_makespan_mean_s"),
                summary["makespan_mean_s"],
                "s",
                _mean_note(how, summary)
                + "other conventions: "
                + _alt(out, f"{key}_mean_s")
                + extra,
            ),
            Row(
                f"{key}_makespan_sd_s",
                f"{key} makespan SD",
                printed(f"{key}_makespan_sd_s"),
                summary["makespan_sd_s"],
                "s",
                f"{how}; other conventions: " + _alt(out, f"{key}_sd_s"),
            ),
        ]
    return rows


def _savings_row(out: dict[str, Any]) -> Row:
    """The saving, and a warning when its interval includes zero."""
    lo, hi = out["savings_ci_pct"]
    caveat = (
        " (it includes 0: the difference of means alone is not significant at this "
        f"level; compare the rank test, Kruskal-Wallis p = {out['kruskal_wallis']['p']:.3g})"
        if lo < 0 < hi
        else ""
    )
    return Row(
        "makespan_savings_pct",
        "mean makespan saved by preemption",
        printed("makespan_savings_pct"),
        out["savings_pct"],
        "%",
        f"1 - preemptive/reactive mean; 95 % bootstrap CI [{lo:.1f}, {hi:.1f}] %" + caveat,
    )


def _episode_rows(out: dict[str, Any]) -> list[Row]:
    return [
        Row(
            f"{key}_episodes",
            f"{key} episodes (one success each)",
            printed("episodes_per_experiment"),
            out[key]["episodes"],
            "count",
            f"{out[key]['attempts']} attempts in {out[key]['episodes']} episodes",
        )
        for key in ("reactive", "preemptive")
    ]


def _abstract_rows(out: dict[str, Any]) -> list[Row]:
    """The abstract's rounded makespans against the measured means."""
    return [
        Row(
            "abstract_reactive_makespan_s",
            "reactive mean makespan as the abstract gives it",
            printed("abstract_reactive_makespan_s"),
            out["reactive"]["makespan_mean_s"],
            "s",
            "the abstract rounds the results section's 101.6 s down",
        ),
        Row(
            "abstract_preemptive_makespan_s",
            "preemptive mean makespan as the abstract gives it",
            printed("abstract_preemptive_makespan_s"),
            out["preemptive"]["makespan_mean_s"],
            "s",
            _abstract_note(out).removeprefix("; "),
        ),
    ]


def _sample_period_row(out: dict[str, Any], period_ms: str) -> Row:
    """The measured sample period against the nominal one that attempt times use."""
    period = out["sample_period_measured_ms"]
    source = out["conventions"]["time_source"]
    used = f"the nominal {period_ms} ms" if source == "samples" else "the timestamps"
    return Row(
        "sample_period_ms",
        "F/T sample period (median over attempts)",
        printed("sample_period_ms"),
        period["median"],
        "ms",
        "duration / (samples - 1) from the timestamps: mean "
        f"{period['mean']:.2f} ms, range {period['min']:.2f}-{period['max']:.2f} ms; "
        f"attempt times use {used} (stats.time_source: {source})",
    )


def _kruskal_row(out: dict[str, Any]) -> Row:
    return Row(
        "kruskal_wallis_p",
        "Kruskal-Wallis p, reactive vs preemptive makespans",
        printed("kruskal_wallis_p"),
        out["kruskal_wallis"]["p"],
        "",
        _kw_note(out),
    )


def fragment(metrics: dict[str, Any], params: dict[str, Any]) -> Fragment:
    """The rows of this stage, with notes computed from the numbers."""
    out = metrics[KEY]
    period_ms = f"{1e3 * float(config.section(params, 'data', 'sample_period_s')):g}"
    timing = _timing(out, period_ms)
    how = _how(out, timing)
    return Fragment(
        rows=[
            *_rate_rows(out),
            *_time_rows(out, timing),
            *_makespan_rows(out, how),
            _savings_row(out),
            *_episode_rows(out),
            *_abstract_rows(out),
            _sample_period_row(out, period_ms),
            _kruskal_row(out),
        ]
    )
