"""Results rows and section of stage `zoo`: the best detector and the makespan-optimal rule.

Reads the stage's metrics (`metrics["zoo"]`, the parsed `metrics/zoo.json`): the best
(model, rule) by training score, the protocol's sizes, the measured preemptive makespan
it is compared with and every model's entry, tabulated by `preempt.analysis.zoo_table`
(the rows of metrics/zoo.csv). Rows best_detector, best_eq1_predicted_preemptive_s,
optimised_threshold, eq1_optimised_preemptive_s; a per-model section.
"""

from __future__ import annotations

from typing import Any

from preempt.analysis.zoo_table import table_rows
from preempt.paper import printed
from preempt.report.rows import Fragment, Row, Section

#: the metrics key this section reads (the report stage's `--input KEY=PATH`)
KEY = "zoo"


def _s(x: float | None, fmt: str = ".1f") -> str:
    return "—" if x is None else format(x, fmt)


def _rule_text(r: dict[str, Any]) -> str:
    return f"θ {r['threshold']:.4g}, start +{r['start_offset_samples']} samples"


def _protocol(summary: dict[str, Any]) -> str:
    sel = summary["selection"]
    return (
        f"chosen on the training experiment only ({sel['validation_attempts']} held-out "
        f"validation attempts, {sel['folds']}-fold CV of Eq. 1 derived, unit step)"
    )


def _best_rows(summary: dict[str, Any]) -> list[Row]:
    """Rows best_detector and best_eq1_predicted_preemptive_s (none without a best)."""
    best = summary["best"]
    if best is None:
        return []
    rule = "the paper's rule" if best["rule"] == "paper" else "CV-selected rule"
    score = (
        "validation makespan (fixed rule, nothing chosen)"
        if best["rule"] == "paper"
        else "CV estimate (pooled out-of-fold decisions)"
    )
    return [
        Row(
            "best_detector",
            "best detector of the zoo: its predicted makespan on training (the choice's score)",
            None,
            best["training_score_s"],
            "s",
            f"{best['model']} with {rule} ({_rule_text(best)}, decision every "
            f"{best['decision_period']} step(s)); score = {score}; {_protocol(summary)}",
        ),
        Row(
            "best_eq1_predicted_preemptive_s",
            "Eq. 1 (derived, unit step) makespan of the best detector, reactive verification",
            printed("preemptive_makespan_mean_s"),
            best["verification_eq1_s"],
            "s",
            f"{best['model']}, {_rule_text(best)}; paper column: the authors' detector, "
            "measured in the preemptive experiment (experiment_stats: "
            f"{_s(summary['measured_preemptive_s'], '.2f')} s); lower is better",
        ),
    ]


def _optimised_rows(summary: dict[str, Any], rows: list[dict[str, Any]]) -> list[Row]:
    """Rows optimised_threshold and eq1_optimised_preemptive_s: the train stage's model
    with its CV-selected rule (none where the zoo did not run it)."""
    fcn = summary["from_train_stage"]
    fcn_cv = next((r for r in rows if r["model"] == fcn and r["rule"] == "cv"), None)
    if fcn_cv is None:
        return []
    return [
        Row(
            "optimised_threshold",
            f"{fcn}'s makespan-optimal threshold (CV on training)",
            None,
            fcn_cv["threshold"],
            "probability",
            f"start +{fcn_cv['start_offset_samples']} samples after contact; "
            f"{_protocol(summary)}; the paper's rule is 0.90 from the first window",
        ),
        Row(
            "eq1_optimised_preemptive_s",
            f"Eq. 1 (derived, unit step) makespan of {fcn} with its optimised rule, reactive "
            "verification",
            printed("preemptive_makespan_mean_s"),
            fcn_cv["verification_eq1_s"],
            "s",
            f"{_rule_text(fcn_cv)}; CV estimate on training {_s(fcn_cv['training_score_s'])} s;"
            " paper column: the authors' detector's measured preemptive makespan",
        ),
    ]


def _section(summary: dict[str, Any], rows: list[dict[str, Any]]) -> Section:
    """The per-model table, with the protocol in words."""
    lines = [
        "Every model through one protocol: traces on the training experiment's held-out "
        "validation split (the split the training used), the rule (threshold θ, start "
        "offset after contact) chosen by cross-validation of Eq. 1's predicted makespan "
        "there, then reported once on the reactive verification set. Training score = CV "
        "estimate (CV rule) or validation makespan (paper rule, nothing chosen). The "
        f"authors' detector measured {_s(summary['measured_preemptive_s'], '.2f')} s in the "
        "preemptive experiment.",
        "",
        "| model | rule | θ | start | period | training score (s) | verification Eq. 1 (s)"
        " | TP | FN | TN | FP | NCS | NCF | MTN (s) |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['model']} | {r['rule']} | {r['threshold']:.4g} | {r['start_offset_samples']} | "
            f"{r['decision_period']} | {_s(r['training_score_s'])} | "
            f"{_s(r['verification_eq1_s'])} | {r['tp']} | {r['fn']} | {r['tn']} | {r['fp']} | "
            f"{r['ncs']} | {r['ncf']} | {_s(r['mtn_s'])} |"
        )
    best = summary["best"]
    if best is not None:
        lines += ["", f"Best by training score: **{best['model']}, {best['rule']} rule**."]
    return Section("Model zoo and decision rules (stage zoo)", "\n".join(lines))


def fragment(metrics: dict[str, Any], params: dict[str, Any]) -> Fragment:
    """The stage's rows and section (`params` is not read: the metrics hold the protocol)."""
    summary = metrics[KEY]
    rows = table_rows(summary["models"].values())
    return Fragment(
        rows=_best_rows(summary) + _optimised_rows(summary, rows),
        sections=[_section(summary, rows)],
    )
