"""The zoo rows and table, built from small hand-written metrics of stage zoo."""

from __future__ import annotations

import copy
from typing import Any

from builders import zoo_metrics, zoo_rule

from preempt.paper import printed
from preempt.report import SECTIONS, zoo

PROTOCOL = (
    "chosen on the training experiment only (50 held-out validation attempts, 5-fold CV of "
    "Eq. 1 derived, unit step)"
)


def test_the_best_detector_and_the_optimised_rule() -> None:
    rows = {r.id: r for r in zoo.fragment({"zoo": zoo_metrics()}, {}).rows}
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
    (section,) = zoo.fragment({"zoo": zoo_metrics()}, {}).sections
    lines = section.markdown.splitlines()
    table = [line for line in lines if line.startswith("| paper_fcn") or line.startswith("| gru")]
    no_ci = "[—, —] | — | [—, —] | — | [—, —]"  # metrics written before the intervals
    counts = "3 | 1 | 2 | 0 | 1 | 1 | 12.5 |"
    assert table == [
        f"| paper_fcn | paper | 0.9 | 0 | 1 | 72.0 | 70.0 | {no_ci} | {counts}",
        f"| paper_fcn | cv | 0.97 | 50 | 1 | 61.0 | 65.0 | {no_ci} | {counts}",
        f"| gru | paper | 0.9 | 0 | 50 | 80.0 | 70.0 | {no_ci} | {counts}",
        f"| gru | cv | 0.97 | 50 | 50 | 75.0 | 65.0 | {no_ci} | {counts}",
    ]
    assert lines[-1] == "Best by training score: **paper_fcn, cv rule**."


def test_no_rows_without_a_best_or_the_train_stage_model() -> None:
    m = copy.deepcopy(zoo_metrics())
    m["best"] = None
    m["reference"] = "khanna_fcn"  # not among the evaluated models
    frag = zoo.fragment({"zoo": m}, {})
    assert frag.rows == []
    assert "Best by training score" not in frag.sections[0].markdown
    assert zoo in SECTIONS and zoo.KEY == "zoo"


def _with_policies() -> dict[str, Any]:
    """The metrics with one stopping policy and intervals, as the zoo now writes them."""
    m = copy.deepcopy(zoo_metrics())

    def ci(value: float, lo: float, hi: float) -> dict[str, Any]:
        return {"value_s": value, "ci_s": [lo, hi], "undefined_replicates": 0}

    verdict = {
        "eq1": ci(58.0, 52.0, 66.0),
        "replay": ci(55.0, 50.0, 61.0),
        "vs_paper_rule": {"eq1": ci(-12.0, -18.0, -5.0), "replay": ci(-10.0, -16.0, -3.0)},
    }
    stop = {
        **zoo_rule(0.9, 0, 59.0, 58.0),
        "kind": "stopping",
        "cv_makespan_s": 57.0,
        "verification_intervals": verdict,
    }
    del stop["threshold"], stop["start_offset_samples"]
    m["models"]["paper_fcn"]["policies"] = {"stop": stop}
    row = {
        "model": "paper_fcn",
        "rule": "stop",
        "threshold": None,
        "start_offset_samples": 0,
        "decision_period": 1,
        "training_score_s": 57.0,
        "verification_eq1_s": 58.0,
        "verification_eq1_ci_low_s": 52.0,
        "verification_eq1_ci_high_s": 66.0,
        "verification_replay_s": 55.0,
        "verification_replay_ci_low_s": 50.0,
        "verification_replay_ci_high_s": 61.0,
        "vs_paper_eq1_s": -12.0,
        "vs_paper_eq1_ci_low_s": -18.0,
        "vs_paper_eq1_ci_high_s": -5.0,
    }
    m["best"] = m["stopping_best"] = row
    m["best_vs_paper_rule"] = {
        "reference": {"model": "paper_fcn", "rule": "paper"},
        "eq1": ci(-12.0, -18.0, -5.0),
        "replay": ci(-10.0, -16.0, -3.0),
    }
    return m


def test_the_policy_rows() -> None:
    frag = zoo.fragment({"zoo": _with_policies()}, {})
    rows = {r.id: r for r in frag.rows}
    assert {k: rows[k].reproduced for k in list(rows)[4:]} == {
        "stopping_policy_eq1_s": 58.0,
        "stopping_policy_replay_s": 55.0,
        "best_replay_makespan_s": 55.0,
        "best_replay_ci_high_s": 61.0,
        "best_vs_paper_rule_diff_s": -12.0,
        "best_vs_paper_rule_diff_ci_high_s": -5.0,
    }
    assert "interval [52.0, 66.0] s; vs the paper's rule -12.0 s [-18.0, -5.0]" in (
        rows["stopping_policy_eq1_s"].note
    )
    assert rows["best_detector"].note.startswith("paper_fcn with policy (policy stop, ")
    line = next(x for x in frag.sections[0].markdown.splitlines() if "| stop |" in x)
    assert line == (
        "| paper_fcn | stop | — | 0 | 1 | 57.0 | 58.0 | [52.0, 66.0] | 55.0 | [50.0, 61.0] | "
        "-12.0 | [-18.0, -5.0] | 3 | 1 | 2 | 0 | 1 | 1 | 12.5 |"
    )


def test_the_findings_say_which_policies_differ_from_the_paper_rule() -> None:
    markdown = zoo.fragment({"zoo": _with_policies()}, {}).sections[0].markdown
    assert "Of the 1 other (model, policy) rows, 1 are faster than their model's paper rule" in (
        markdown
    )
    assert "(paper_fcn stop) and 0 slower" in markdown
    assert "(paper_fcn, stop) against its paper rule: 12.0 s faster [-18.0, -5.0], the " in (
        markdown
    )
    assert "the interval excludes 0" in markdown


def test_an_interval_across_zero_is_not_a_ranking() -> None:
    assert zoo._verdict(3.0, -1.0, 7.0) == (
        "3.0 s slower [-1.0, 7.0], the interval includes 0: not distinguishable"
    )
    assert zoo._verdict(3.0, 1.0, 7.0) == "3.0 s slower [1.0, 7.0], the interval excludes 0"
    assert zoo._verdict(-2.0, None, 1.0) == (
        "2.0 s faster, no interval (undefined bootstrap replicates)"
    )


def test_the_findings_compare_calibrated_variants_with_their_raw_twins() -> None:
    m = _with_policies()
    stop = m["models"]["paper_fcn"]["policies"]["stop"]
    cal = copy.deepcopy(stop)
    cal["cv_makespan_s"] = 55.0
    cal["policy"] = {
        "calibrator": {"method": "temperature"},
        "training_calibration": {"ece_window_raw": 0.2, "ece_window_oof": 0.05},
    }
    cal["verification_intervals"]["vs_uncalibrated"] = {
        "policy": "stop",
        "eq1": {"value_s": -3.0, "ci_s": [-6.0, -1.0]},
        "replay": {"value_s": -2.0, "ci_s": [-5.0, 1.0]},
    }
    m["models"]["paper_fcn"]["policies"]["stop_cal"] = cal
    markdown = zoo.fragment({"zoo": m}, {}).sections[0].markdown
    assert "the out-of-fold window ECE on training is lower than raw for 1 of 1 models" in (
        markdown
    )
    assert "1 of 1 calibrated variants score lower on training CV than their raw twin" in markdown
    assert "of 1 pairs 1 are faster with an interval below 0 (paper_fcn stop_cal)" in markdown
    assert "It runs on the model's raw probabilities" in markdown  # the chosen one is raw
    m["stopping_best"] = {**m["stopping_best"], "rule": "stop_cal"}
    markdown = zoo.fragment({"zoo": m}, {}).sections[0].markdown
    assert "It reads P(failure) after temperature calibration on the training traces" in markdown
    raw_only = zoo.fragment({"zoo": _with_policies()}, {}).sections[0].markdown
    assert "Calibrated variants" not in raw_only
