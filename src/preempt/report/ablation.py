"""Results rows and section of the training ablation: paired arm differences, the arm table.

Reads stage `ablation_eval`'s `metrics/ablation/comparison.json`
(`metrics["ablation_comparison"]`: the paired comparisons of `preempt.analysis.ablation`)
and `metrics/ablation/summary.json` (`metrics["ablation_summary"]`: mean ± SD per arm),
and params `ablation` for the budget every note states. Rows
`ablation_<id>_<metric>_diff` are alternative - baseline, mean over seeds.
"""

from __future__ import annotations

from typing import Any

from preempt.report.rows import Fragment, Row, Section
from preempt.training.aggregate import to_markdown

#: the metrics keys this section reads (the report stage's `--input KEY=PATH`)
SUMMARY_KEY = "ablation_summary"
COMPARISON_KEY = "ablation_comparison"

#: metrics that become results rows (per comparison): row id suffix, quantity, unit
ROWS = {
    "val_eq1_preemptive_s": (
        "makespan_diff_s",
        "Eq. 1 preemptive makespan on the validation attempts",
        "s",
    ),
    "val_attempt_auc": (
        "attempt_auc_diff",
        "per-attempt ROC AUC (mean P(failure)) on the validation attempts",
        "1",
    ),
}
#: the summary's columns shown in the section's table (those the jobs report)
SHOWN = (
    "val_loss",
    "val_window_auc",
    "val_attempt_auc",
    "val_attempt_bacc",
    "val_eq1_preemptive_s",
    "val_eq9_reactive_s",
    "test_eq1_preemptive_s",
    "best_epoch",
    "global_steps",
)


def _g(x: float | None, digits: int = 3) -> str:
    return "—" if x is None else f"{x:.{digits}g}"


def budget(ablation: dict[str, Any]) -> str:
    """The training budget of the arms, as every note states it."""
    return (
        f"budget `ablation={ablation['name']}`: {ablation['max_attempts']} training attempts "
        f"(val fraction {ablation['val_fraction']}), stream <= {ablation['stream']['max_epochs']} "
        f"epochs, windows <= {ablation['windows']['max_epochs']}, early stopping on val/loss"
    )


def _row(c: dict[str, Any], metric: str, r: dict[str, Any], spent: str) -> Row:
    suffix, quantity, unit = ROWS[metric]
    return Row(
        id=f"ablation_{c['id']}_{suffix}",
        quantity=f"{quantity}: {c['alternative']} - {c['baseline']}",
        paper=None,
        reproduced=r["diff_mean"],
        unit=unit,
        note=(
            f"paired over seeds {r['seeds']}: difference SD {_g(r['diff_sd'])}, "
            f"paired t p = {_g(r['paired_t_p'])}; {c['baseline']} "
            f"{_g(r['baseline_mean'], 4)} ± {_g(r['baseline_sd'])}, "
            f"{c['alternative']} {_g(r['alternative_mean'], 4)} ± "
            f"{_g(r['alternative_sd'])} (mean ± SD over seeds); {spent}"
        ),
    )


def rows(comparisons: list[dict[str, Any]], spent: str) -> list[Row]:
    """One row per comparison and `ROWS` metric with a defined difference."""
    out = []
    for c in comparisons:
        for metric in ROWS:
            r = c["metrics"].get(metric)  # a metric the jobs did not report: no row
            if r is not None and r["diff_mean"] is not None:
                out.append(_row(c, metric, r, spent))
    return out


def section(configurations: list[dict[str, Any]], spent: str) -> Section:
    """The arm table (mean ± SD over seeds of the `SHOWN` metrics) with how to read it."""
    columns = configurations[0] if configurations else {}
    shown = [m for m in SHOWN if f"{m}_mean" in columns]
    return Section(
        "Training ablation (stage ablation)",
        f"Mean ± SD over seeds at each job's best validation checkpoint; {spent}. "
        "`val_*` on the validation attempts (selection data), `test_*` on the held-out "
        "reactive experiment (never selected on). Eq. 1: derived chain, unit step, the "
        "paper's rule (params detect).\n\n" + to_markdown(configurations, shown),
    )


def fragment(metrics: dict[str, Any], params: dict[str, Any]) -> Fragment:
    """The rows `ablation_<id>_*` and the section of the arm table."""
    spent = budget(params["ablation"])
    return Fragment(
        rows=rows(metrics[COMPARISON_KEY]["comparisons"], spent),
        sections=[section(metrics[SUMMARY_KEY]["configurations"], spent)],
    )
