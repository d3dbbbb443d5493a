"""The detect rows, built from small hand-written metrics of stage detect."""

from __future__ import annotations

import copy
from typing import Any

from preempt.paper import printed
from preempt.report import SECTIONS, detect

AUTHORS = {
    "experiment": "preemptive",
    "attempts": 330,
    "preempted": 152,
    "preempted_fraction": 0.4606,
    "non_classified": 73,
    "non_classified_fraction": 0.2212,
    "mtn_s": 19.5,
    "first_output_after_contact_samples": 457.0,
    "first_output_after_contact_s": 9.14,
    "attempts_with_output_and_contact": 329,
}
NO_MODEL: dict[str, Any] = {
    "rule": {
        "threshold": 0.9,
        "comparison": ">",
        "window": 350,
        "start": "contact",
        "start_offset_samples": 0,
    },
    "time_source": "samples",
    "authors_detector": AUTHORS,
}
COUNTS = {"tp": 30, "fn": 10, "tn": 40, "fp": 5, "ncs": 5, "ncf": 10}


def _with_model() -> dict[str, Any]:
    m = copy.deepcopy(NO_MODEL)
    m["held_out"] = {
        "experiment": "reactive",
        "attempts": 100,
        "counts": COUNTS,
        "rates": {k: v / 100 for k, v in COUNTS.items()},
        "mts_s": 31.7,
        "mtf_s": 69.3,
        "mtn_s": 36.0,
        "mtp_s": 20.0,
    }
    m["eq1"] = {
        "eq1_printed_s": 70.58,
        "derived_step1_s": 74.38,
        "derived_step0_s": 71.79,
        "derived_validity_rule_s": None,
        "measured_preemptive_s": 83.4,
        "error_pct": -10.8,
        "printed_error_pct": -15.4,
    }
    m["agreement"] = {
        "experiment": "preemptive",
        "rule_start": {"agreement_pct": 40.3},
        "aligned_to_recorded_start": {"agreement_pct": 38.8, "time_diff_mean_s": -1.164},
    }
    return m


RULE = (
    "P > 0.9, 350-sample windows from contact + 0; times from the attempt's first sample (samples)"
)


def test_without_a_model_only_the_authors_rows() -> None:
    frag = detect.fragment({"detect": NO_MODEL}, {})
    mtn, lag = frag.rows
    assert mtn.id == "authors_detector_mtn_s" and mtn.reproduced == 19.5
    assert mtn.note == (
        f"preemptive: 152 of 330 attempts preempted, 73 non-classified; paper's MTN "
        f"{printed('mtn_s')} s is compared in row mtn_s"
    )
    assert lag.id == "authors_first_output_after_contact_s"
    assert lag.paper == printed("prediction_start_s") and lag.reproduced == 9.14
    (section,) = frag.sections
    assert section.markdown == (
        f"Rule: {RULE}. The authors' recorded detector, reconstructed with the same rule on "
        "preemptive: MTN 19.5 s, preempted 0.4606, non-classified 0.2212 of attempts; its "
        "first output follows our contact index by 457 samples (median), not the 350 of the "
        "paper's text."
    )


def test_the_held_out_rows_and_eq1() -> None:
    rows = {r.id: r for r in detect.fragment({"detect": _with_model()}, {}).rows}
    assert list(rows)[:6] == [f"confusion_{c}" for c in COUNTS]
    tp = rows["confusion_tp"]
    assert tp.quantity == "TP count (P_TP = 0.300)" and tp.reproduced == 30
    assert tp.note == (
        f"our detector on reactive (100 attempts); {RULE}; Fig. 2D, where the paper shows it, "
        "has no image in the source"
    )
    assert rows["mtn_s"].paper == printed("mtn_s") and rows["mtn_s"].reproduced == 36.0
    eq1 = rows["eq1_predicted_preemptive_s"]
    assert eq1.reproduced == 74.38
    assert eq1.note == (
        "Eq. 1's chain, FN and TN cut at their decision; continuous time 71.79 s; as printed "
        "70.58 s; with the paper's validity rule — s"
    )
    err = rows["eq1_error_pct"]
    assert err.reproduced == -10.8 and err.note.startswith(
        "derived form against the measured 83.4 s (experiment_stats); printed form -15.4 %"
    )
    agree = rows["detector_agreement_pct"]
    assert agree.reproduced == 38.8
    assert agree.note.endswith("with the rule's start: 40.3 %; mean decision time difference "
                               "where both decided alike: -1.164 s")  # fmt: skip
    assert "replay_makespan_mean_s" not in rows  # no model_vs_experiment in these metrics


def test_intervals_read_as_the_stage_computed_them() -> None:
    """A bootstrap interval without finite draws is a dash; a replay's end is a
    replicate's mean, and null in the metrics is an infinite one (no episode ended)."""
    assert detect._ci([None, None]) == "—"
    assert detect._ci([29.63, 80.0]) == "[29.6, 80.0]"
    assert detect._replay_ci([29.63, None]) == "[29.6, inf]"
    assert detect._replay_ci([29.63, 80.0]) == "[29.6, 80.0]"


def test_detect_is_a_section_of_the_report() -> None:
    assert detect in SECTIONS and detect.KEY == "detect"
