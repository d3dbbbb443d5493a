"""The simulator's rows (calibration, closed loop), built from small hand-written metrics."""

from __future__ import annotations

import copy
import math
from typing import Any

import pytest

from preempt.paper import printed
from preempt.report import SECTIONS, sim_calibration, sim_closed_loop

PARAMS = {"sim": {"lateral_sd": 0.000875}}


def _level(noise_mm: float, attempts: int, successes: int) -> dict[str, Any]:
    return {
        "noise_sd_mm": noise_mm,
        "attempts": attempts,
        "successes": successes,
        "success_rate": successes / attempts,
    }


CALIBRATION = {"levels": [_level(0.0, 60, 60), _level(0.875, 60, 32), _level(1.75, 60, 12)]}

CLOSED_LOOP: dict[str, Any] = {
    "reactive": {
        "episodes": 120,
        "makespan": {"mean_s": 80.9},
        "confusion": {"rates": {"tp": 0.35, "fn": 0.2, "tn": 0.42, "fp": 0.0}},
    },
    "preemptive": {"episodes": 110, "makespan": {"mean_s": 53.9}},
    "predictions": {
        "eq9_derived_step1_s": 82.6,
        "eq1": {"eq1_printed_s": 57.4, "derived_step1_s": 57.3},
    },
    "saving_pct": 33.4,
}


def test_the_failure_rate_row_is_at_the_lateral_noise_of_params() -> None:
    (row,) = sim_calibration.fragment({"sim_calibration": CALIBRATION}, PARAMS).rows
    assert row.id == "sim_failure_rate"
    assert row.quantity == "Simulated failure rate, lateral noise N(0, 0.875 mm)"
    assert row.paper == printed("training_failure_rate")
    assert row.reproduced == pytest.approx(28 / 60)
    assert row.note.startswith("28/60 scripted attempts; ")
    # another noise: the row follows params
    (other,) = sim_calibration.fragment(
        {"sim_calibration": CALIBRATION}, {"sim": {"lateral_sd": 0.00175}}
    ).rows
    assert other.reproduced == pytest.approx(48 / 60) and "N(0, 1.75 mm)" in other.quantity


def test_no_row_when_the_lateral_noise_was_not_calibrated() -> None:
    params = {"sim": {"lateral_sd": 0.001}}
    assert sim_calibration.fragment({"sim_calibration": CALIBRATION}, params).rows == []


def test_the_closed_loop_rows_in_order_with_their_notes() -> None:
    rows = sim_closed_loop.fragment({"sim_closed_loop": CLOSED_LOOP}, PARAMS).rows
    assert [(r.id, r.reproduced) for r in rows] == [
        ("sim_reactive_makespan_s", 80.9),
        ("sim_preemptive_makespan_s", 53.9),
        ("sim_eq9_predicted_s", 82.6),
        ("sim_eq1_predicted_s", 57.3),
        ("sim_eq1_printed_s", 57.4),
        ("sim_makespan_saving_pct", 33.4),
        ("sim_detector_p_tn", 0.42),
        ("sim_detector_p_fn", 0.2),
    ]
    assert all(r.paper is None for r in rows)
    assert rows[0].note == "120 simulated episodes; sum of attempt times to first success"
    assert rows[1].note.startswith("110 simulated episodes")
    assert rows[6].quantity == "Simulated P_TN (reactive attempts)"
    assert [r.unit for r in rows] == ["s"] * 5 + ["%", "fraction", "fraction"]


def test_quantities_the_run_could_not_give_are_left_out() -> None:
    metrics = copy.deepcopy(CLOSED_LOOP)
    del metrics["predictions"]["eq9_derived_step1_s"]  # predictions() omits it then
    metrics["predictions"]["eq1"]["derived_step1_s"] = None
    metrics["saving_pct"] = math.nan
    rows = sim_closed_loop.fragment({"sim_closed_loop": metrics}, PARAMS).rows
    ids = {r.id for r in rows}
    assert {"sim_eq9_predicted_s", "sim_eq1_predicted_s", "sim_makespan_saving_pct"}.isdisjoint(ids)
    assert len(rows) == 5


def test_the_sim_sections_close_the_table() -> None:
    assert SECTIONS[-2:] == (sim_calibration, sim_closed_loop)
