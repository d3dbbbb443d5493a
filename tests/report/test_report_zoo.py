"""The zoo rows and table, built from small hand-written metrics of stage zoo."""

from __future__ import annotations

import copy
from typing import Any

from preempt.paper import printed
from preempt.report import SECTIONS, zoo

COUNTS = {"tp": 3, "fn": 1, "tn": 2, "fp": 0, "ncs": 1, "ncf": 1}


def _rule(threshold: float, offset: int, val: float | None, ver: float) -> dict[str, Any]:
    return {
        "threshold": threshold,
        "start_offset_samples": offset,
        "training_validation": {"eq1": {"derived_step1_s": val}},
        "verification": {
            "eq1": {"derived_step1_s": ver, "eq1_printed_s": ver - 1.0},
            "counts": COUNTS,
            "mtn_s": 12.5,
            "mtp_s": 20.0,
        },
    }


def _entry(name: str, period: int, paper_val: float, cv: float) -> dict[str, Any]:
    return {
        "model": name,
        "decision_period": period,
        "paper_rule": _rule(0.9, 0, paper_val, 70.0),
        "cv_rule": {**_rule(0.97, 50, 60.0, 65.0), "cv_makespan_s": cv},
    }


def _metrics() -> dict[str, Any]:
    models = {"paper_fcn": _entry("paper_fcn", 1, 72.0, 61.0), "gru": _entry("gru", 50, 80.0, 75.0)}
    best = {
        "model": "paper_fcn",
        "rule": "cv",
        "threshold": 0.97,
        "start_offset_samples": 50,
        "decision_period": 1,
        "training_score_s": 61.0,
        "verification_eq1_s": 65.0,
    }
    return {
        "from_train_stage": "paper_fcn",
        "selection": {"validation_attempts": 50, "folds": 5},
        "measured_preemptive_s": 83.4037,
        "best": best,
        "models": models,
    }


PROTOCOL = (
    "chosen on the training experiment only (50 held-out validation attempts, 5-fold CV of "
    "Eq. 1 derived, unit step)"
)


def test_the_best_detector_and_the_optimised_rule() -> None:
    rows = {r.id: r for r in zoo.fragment({"zoo": _metrics()}, {}).rows}
    assert list(rows) == [
        "best_detector",
        "best_eq1_predicted_preemptive_s",
        "optimised_threshold",
        "eq1_optimised_preemptive_s",
    ]
    best = rows["best_detector"]
    assert best.reproduced == 61.0
    assert best.note == (
        "paper_fcn with CV-selected rule (θ 0.97, start +50 samples, decision every 1 step(s)); "
        f"score = CV estimate (pooled out-of-fold decisions); {PROTOCOL}"
    )
    ver = rows["best_eq1_predicted_preemptive_s"]
    assert ver.paper == printed("preemptive_makespan_mean_s") and ver.reproduced == 65.0
    assert "(experiment_stats: 83.40 s); lower is better" in ver.note
    assert rows["optimised_threshold"].reproduced == 0.97
    assert rows["eq1_optimised_preemptive_s"].note == (
        "θ 0.97, start +50 samples; CV estimate on training 61.0 s; paper column: the "
        "authors' detector's measured preemptive makespan"
    )


def test_the_table_has_one_line_per_model_and_rule() -> None:
    (section,) = zoo.fragment({"zoo": _metrics()}, {}).sections
    lines = section.markdown.splitlines()
    table = [line for line in lines if line.startswith("| paper_fcn") or line.startswith("| gru")]
    assert table == [
        "| paper_fcn | paper | 0.9 | 0 | 1 | 72.0 | 70.0 | 3 | 1 | 2 | 0 | 1 | 1 | 12.5 |",
        "| paper_fcn | cv | 0.97 | 50 | 1 | 61.0 | 65.0 | 3 | 1 | 2 | 0 | 1 | 1 | 12.5 |",
        "| gru | paper | 0.9 | 0 | 50 | 80.0 | 70.0 | 3 | 1 | 2 | 0 | 1 | 1 | 12.5 |",
        "| gru | cv | 0.97 | 50 | 50 | 75.0 | 65.0 | 3 | 1 | 2 | 0 | 1 | 1 | 12.5 |",
    ]
    assert lines[-1] == "Best by training score: **paper_fcn, cv rule**."


def test_no_rows_without_a_best_or_the_train_stage_model() -> None:
    m = copy.deepcopy(_metrics())
    m["best"] = None
    m["from_train_stage"] = "khanna_fcn"  # not among the evaluated models
    frag = zoo.fragment({"zoo": m}, {})
    assert frag.rows == []
    assert "Best by training score" not in frag.sections[0].markdown
    assert zoo in SECTIONS and zoo.KEY == "zoo"
