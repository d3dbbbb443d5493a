"""The zoo's table: one row per (model, policy) and the best detector by training score.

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
    "verification_eq1_ci_low_s",
    "verification_eq1_ci_high_s",
    "verification_replay_s",
    "verification_replay_ci_low_s",
    "verification_replay_ci_high_s",
    "vs_paper_eq1_s",
    "vs_paper_eq1_ci_low_s",
    "vs_paper_eq1_ci_high_s",
    "vs_paper_replay_s",
    "vs_paper_replay_ci_low_s",
    "vs_paper_replay_ci_high_s",
)
#: the fixed rules of the grid search, as (entry key, row name)
GRID_RULES = (("paper_rule", "paper"), ("cv_rule", "cv"))


def score(entry: dict[str, Any], rule: str) -> float | None:
    """The training-only score that picks the best detector: the CV estimate for a rule
    or policy fitted on training, the validation makespan for the paper's fixed rule."""
    if rule == "cv_rule":
        return entry["cv_rule"]["cv_makespan_s"]
    if rule == "paper_rule":
        return entry["paper_rule"]["training_validation"]["eq1"]["derived_step1_s"]
    return entry["policies"][rule]["cv_makespan_s"]


def _interval_columns(r: dict[str, Any]) -> dict[str, Any]:
    """Verification intervals and the paired difference against the paper's rule (None
    in metrics written before the zoo had them)."""
    v = r.get("verification_intervals")
    out: dict[str, Any] = {}
    for prefix, part in (("verification", v), ("vs_paper", v and v["vs_paper_rule"])):
        for form in ("eq1", "replay"):
            x = part[form] if part else {"value_s": None, "ci_s": [None, None]}
            if not (prefix == "verification" and form == "eq1"):
                out[f"{prefix}_{form}_s"] = x["value_s"]
            out[f"{prefix}_{form}_ci_low_s"], out[f"{prefix}_{form}_ci_high_s"] = x["ci_s"]
    return out


def _rules(entry: dict[str, Any]) -> list[tuple[str, str, dict[str, Any]]]:
    """(key, row name, rule) of every policy of a model entry, in table order."""
    grid = [(key, name, entry[key]) for key, name in GRID_RULES]
    return grid + [(name, name, p) for name, p in entry.get("policies", {}).items()]


def table_rows(entries: Iterable[dict[str, Any]]) -> list[dict[str, Any]]:
    """One row per (model, policy) for metrics/zoo.csv, models in their order."""
    rows = []
    for e in entries:
        for key, name, r in _rules(e):
            ver = r["verification"]
            rows.append(
                {
                    "model": e["model"],
                    "rule": name,
                    "threshold": r.get("threshold"),
                    "start_offset_samples": r.get("start_offset_samples", 0),
                    "decision_period": e["decision_period"],
                    "training_score_s": score(e, key),
                    "training_validation_eq1_s": r["training_validation"]["eq1"]["derived_step1_s"],
                    "verification_eq1_s": ver["eq1"]["derived_step1_s"],
                    "verification_eq1_printed_s": ver["eq1"]["eq1_printed_s"],
                    **{k: ver["counts"][k] for k in ("tp", "fn", "tn", "fp", "ncs", "ncf")},
                    "mtn_s": ver["mtn_s"],
                    "mtp_s": ver["mtp_s"],
                    **_interval_columns(r),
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
