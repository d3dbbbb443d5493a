"""Rows and section of stage `zoo` per recording day (issue 25): is the gap a day shift?

Reads the zoo's metrics (`metrics/zoo.json`): every rule's `per_day` verdicts (Eq. 1 and
replay per lab-local recording day with a bootstrap of that day's episodes,
`preempt.analysis.days`), the days themselves (`recording_days`) and the best row's
training-vs-verification difference (`best_training_vs_verification`). Rows
`verification_day_eq1_s@DATE` (the chosen detector on each day) and
`train_cv_vs_verification_gap_s`; a section with every verification row of the report per
day: the chosen detector, the reference model's paper and CV rule, the stopping policy
chosen on training and each model's best row by training score.
"""

from __future__ import annotations

from typing import Any

from preempt.analysis.zoo_table import best_of, table_rows
from preempt.report.rows import Row, Section

#: the row id of the chosen detector's makespan on one day: PREFIX@YYYY-MM-DD
DAY_ROW = "verification_day_eq1_s"
GAP_ROW = "train_cv_vs_verification_gap_s"


def _s(x: float | None) -> str:
    return "—" if x is None else f"{x:.1f}"


def _ci(ci: list[float | None]) -> str:
    return f"[{_s(ci[0])}, {_s(ci[1])}]"


def per_day(summary: dict[str, Any], model: str, rule: str) -> dict[str, Any]:
    """{date: verdict} of `model`'s row `rule` ({} in metrics without per-day verdicts)."""
    entry = summary["models"][model]
    key = {"paper": "paper_rule", "cv": "cv_rule"}.get(rule)
    found = entry[key] if key else entry.get("policies", {}).get(rule, {})
    return (found.get("verification_intervals") or {}).get("per_day") or {}


def _since(summary: dict[str, Any], date: str) -> str:
    days = summary["recording_days"]["days_since_training"].get(date)
    return "?" if days is None else str(days)


def day_rows(summary: dict[str, Any]) -> list[Row]:
    """One row per verification day: the chosen detector's Eq. 1 that day."""
    best = summary.get("best")
    if best is None or summary.get("recording_days") is None:
        return []
    rows = []
    for date, v in per_day(summary, best["model"], best["rule"]).items():
        rows.append(
            Row(
                f"{DAY_ROW}@{date}",
                f"Eq. 1 (derived, unit step) makespan of the best detector, reactive "
                f"verification attempts recorded on {date}",
                None,
                v["eq1"]["value_s"] if _finite(v["eq1"]["value_s"]) else None,
                "s",
                f"{best['model']}, {best['rule']} rule; {v['attempts']} attempts, "
                f"{_since(summary, date)} days after the training day; that day's own "
                f"confusion and mean times; 95 % bootstrap of that day's episodes "
                f"{_ci(v['eq1']['ci_s'])} s{_versus_reference(summary, date)}",
            )
        )
    return rows


def _versus_reference(summary: dict[str, Any], date: str) -> str:
    """The best row minus the reference's paper rule on one day, in words ('' without)."""
    versus = summary.get("best_vs_paper_rule_per_day")
    diff = versus and versus["days"].get(date)
    if not diff:
        return ""
    eq1 = diff["eq1"]
    return (
        f"; minus {versus['reference']['model']} with the paper's rule that day (paired) "
        f"{_s(eq1['value_s'])} s {_ci(eq1['ci_s'])}"
    )


def _finite(x: float | None) -> bool:
    return x is not None and x not in (float("inf"), float("-inf"))


def gap_row(summary: dict[str, Any]) -> list[Row]:
    """The chosen detector's verification Eq. 1 minus its out-of-fold training score."""
    gap = summary.get("best_training_vs_verification")
    if gap is None:
        return []
    diff, train, ver = gap["difference"]["eq1"], gap["training"]["eq1"], gap["verification"]["eq1"]
    return [
        Row(
            GAP_ROW,
            "verification Eq. 1 minus out-of-fold training score of the best detector",
            None,
            diff["value_s"] if _finite(diff["value_s"]) else None,
            "s",
            f"{gap['model']}, {gap['rule']} rule; positive = verification slower than "
            f"training promised; training {_s(train['value_s'])} s {_ci(train['ci_s'])}, "
            f"verification {_s(ver['value_s'])} s {_ci(ver['ci_s'])}; 95 % interval of the "
            f"difference {_ci(diff['ci_s'])} s from two independent bootstraps (training "
            "attempts, verification episodes); the choice's own optimism (the lowest of "
            "many training scores) is not in it",
        )
    ]


def _subjects(summary: dict[str, Any]) -> list[tuple[str, str, str]]:
    """(what, model, rule) of every verification row the report gives, once each."""
    rows = table_rows(summary["models"].values())
    ref = summary["reference"]
    out = []
    if summary.get("best"):
        out.append(("best detector", summary["best"]["model"], summary["best"]["rule"]))
    out += [("reference, paper's rule", ref, "paper"), ("reference, CV rule", ref, "cv")]
    if summary.get("stopping_best"):
        stop = summary["stopping_best"]
        out.append(("stopping policy", stop["model"], stop["rule"]))
    for model in summary["models"]:
        best = best_of([r for r in rows if r["model"] == model])
        if best is not None:
            out.append((f"best of {model}", model, best["rule"]))
    seen: set[tuple[str, str]] = set()
    unique = []
    for what, model, rule in out:
        if (model, rule) not in seen and (model, rule) in {(r["model"], r["rule"]) for r in rows}:
            seen.add((model, rule))
            unique.append((what, model, rule))
    return unique


def section(summary: dict[str, Any]) -> list[Section]:
    """Each verification row of the report per recording day, with intervals."""
    rec = summary.get("recording_days")
    if rec is None:
        return []
    dates = list(rec["verification"])
    head = " | ".join(f"{d} (+{_since(summary, d)} d, n {rec['verification'][d]})" for d in dates)
    training = ", ".join(f"{d} (n {n})" for d, n in rec["training"].items())
    lines = [
        f"A recording day is the {rec['definition']} (UTC{rec['lab_utc_offset_h']:+g} h, "
        f"decision 0042). Training: {training}. "
        "Per day: Eq. 1 (derived, unit step) from that day's attempts alone (its confusion "
        "and its MTS/MTF/MTN), 95 % bootstrap of that day's episodes; Δ: against the same "
        "model's paper rule that day, paired.",
        "",
        f"| row | model | rule | {head} |",
        "|---|---|---|" + "---|" * len(dates),
    ]
    for what, model, rule in _subjects(summary):
        days = per_day(summary, model, rule)
        cells = []
        for d in dates:
            v = days.get(d)
            if v is None:
                cells.append("—")
                continue
            diff = v["vs_paper_rule"]["eq1"]
            delta = "" if rule == "paper" else f"; Δ {_s(diff['value_s'])} {_ci(diff['ci_s'])}"
            cells.append(f"{_s(v['eq1']['value_s'])} {_ci(v['eq1']['ci_s'])}{delta}")
        lines.append(f"| {what} | {model} | {rule} | {' | '.join(cells)} |")
    versus = summary.get("best_vs_paper_rule_per_day")
    if versus:
        ref = versus["reference"]["model"]
        cells = [
            f"{_s(x['eq1']['value_s'])} {_ci(x['eq1']['ci_s'])}"
            if (x := versus["days"].get(day))
            else "—"
            for day in dates
        ]
        lines.append(f"| best detector − {ref} paper's rule (paired) | | | {' | '.join(cells)} |")
    return [Section("Verification per recording day (stage zoo)", "\n".join(lines))]
