"""The zoo's table: one row per (model, rule) and the best detector by training score.

Pure reshaping of the per-model entries of `preempt.analysis.zoo.evaluate_model` (as
metrics/zoo.json keeps them under `models`), so the zoo stage (metrics/zoo.csv) and the
report (`preempt.report.zoo`) build the same rows without importing the models.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

#: the columns of metrics/zoo.csv, in order
CSV_COLUMNS = (
    "model",
    "rule",
    "threshold",
    "start_offset_samples",
    "decision_period",
    "training_score_s",
    "training_validation_eq1_s",
    "verification_eq1_s",
    "verification_eq1_printed_s",
    "tp",
    "fn",
    "tn",
    "fp",
    "ncs",
    "ncf",
    "mtn_s",
    "mtp_s",
)


def score(entry: dict[str, Any], rule: str) -> float | None:
    """The training-only score that picks the best detector: the CV estimate for the
    selected rule, the validation makespan for the paper's fixed rule."""
    if rule == "cv_rule":
        return entry["cv_rule"]["cv_makespan_s"]
    return entry["paper_rule"]["training_validation"]["eq1"]["derived_step1_s"]


def table_rows(entries: Iterable[dict[str, Any]]) -> list[dict[str, Any]]:
    """One row per (model, rule) for metrics/zoo.csv, models in their order."""
    rows = []
    for e in entries:
        for rule in ("paper_rule", "cv_rule"):
            r = e[rule]
            ver = r["verification"]
            rows.append(
                {
                    "model": e["model"],
                    "rule": "paper" if rule == "paper_rule" else "cv",
                    "threshold": r["threshold"],
                    "start_offset_samples": r["start_offset_samples"],
                    "decision_period": e["decision_period"],
                    "training_score_s": score(e, rule),
                    "training_validation_eq1_s": r["training_validation"]["eq1"]["derived_step1_s"],
                    "verification_eq1_s": ver["eq1"]["derived_step1_s"],
                    "verification_eq1_printed_s": ver["eq1"]["eq1_printed_s"],
                    **{k: ver["counts"][k] for k in ("tp", "fn", "tn", "fp", "ncs", "ncf")},
                    "mtn_s": ver["mtn_s"],
                    "mtp_s": ver["mtp_s"],
                }
            )
    return rows


def best_of(rows: list[dict[str, Any]]) -> dict[str, Any] | None:
    """The (model, rule) with the smallest training score (ties: first in table order)."""
    scored = [r for r in rows if r["training_score_s"] is not None]
    return min(scored, key=lambda r: r["training_score_s"]) if scored else None


def point(rule: dict[str, Any]) -> dict[str, Any]:
    """A rule's point on fig_threshold: its threshold, offset and makespans."""
    return {
        "threshold": rule["threshold"],
        "start_offset_samples": rule["start_offset_samples"],
        "verification_s": rule["verification"]["eq1"]["derived_step1_s"],
        "training_validation_s": rule["training_validation"]["eq1"]["derived_step1_s"],
        "cv_s": rule.get("cv_makespan_s"),
    }
