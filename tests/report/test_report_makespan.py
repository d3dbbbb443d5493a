"""The makespan rows and section, built from a small metrics dict with known numbers."""

from __future__ import annotations

import copy
from typing import Any

import pytest

from preempt.paths import PROJECT_ROOT
from preempt.report import SECTIONS
from preempt.report import makespan as report

FORMS = {
    "Eq. 9 (reactive)": {
        "derived": "D9",
        "continuous": "C9",
        "printed": "P9",
        "agrees_with_printed": True,
        "printed_minus_derived": "0",
    },
    "Eq. 1 (preemptive)": {
        "derived": "D1",
        "continuous": "C1",
        "printed": "P1",
        "agrees_with_printed": False,
        "printed_minus_derived": "-p_NCF*X",
    },
    "preemptive, both": {
        "derived": "DB",
        "continuous": "CB",
        "printed": None,
        "agrees_with_printed": None,
        "printed_minus_derived": None,
    },
}
NUMBERS: dict[str, Any] = {
    "step_s": 1.0,
    "operating_point": {
        "p_success": 0.5,
        "mts_s": 40.0,
        "mtf_s": 60.0,
        "mtn_s": 20.0,
        "mtn_assumed": False,
        "joint": {"tp": 0.3, "fn": 0.1, "tn": 0.25, "fp": 0.05, "ncs": 0.1, "ncf": 0.2},
        "predictor_is_placeholder": False,
    },
    "reactive": {
        "printed_s": 102.0,
        "derived_s": 102.0,
        "continuous_s": 100.0,
        "monte_carlo_s": 99.5,
        "monte_carlo_se_s": 0.25,
        "measured_s": 100.0,
        "expected_attempts": 2.0,
    },
    "preemptive": {
        "printed_s": 60.0,
        "eq1_chain_s": 64.0,
        "derived_s": 64.0,
        "continuous_s": 62.0,
        "monte_carlo_s": 61.5,
        "monte_carlo_se_s": 0.5,
        "measured_s": 70.0,
        "expected_attempts": 2.5,
        "regime": "valid",
        "validity_conditions_applied": True,
    },
    "saved_s": 38.0,
    "break_even": {},
    "derived_forms": FORMS,
}


def _fragment(numbers: dict[str, Any] = NUMBERS) -> Any:
    return report.fragment({report.KEY: numbers}, {})


def test_rows_from_the_metrics() -> None:
    rows = {r.id: r for r in _fragment().rows}
    assert list(rows) == ["eq9_reactive_predicted_s", "eq9_error_pct", "eq1_printed_vs_derived"]
    eq9 = rows["eq9_reactive_predicted_s"]
    assert (eq9.reproduced, eq9.paper, eq9.unit) == (102.0, None, "s")
    assert eq9.note == (
        "printed Eq. 9 102.00 s, derived 102.00 s, continuous 100.00 s, Monte Carlo 99.50 "
        "± 0.25 s; measured 100.00 s (metrics/experiment_stats.json)"
    )
    assert rows["eq9_error_pct"].reproduced == pytest.approx(2.0)
    assert rows["eq9_error_pct"].note.endswith("derived (discrete) +2.00 %, continuous +0.00 %")
    eq1 = rows["eq1_printed_vs_derived"]
    assert eq1.reproduced == pytest.approx(-4.0)
    assert "printed 60.00 s vs Eq. 1's chain 64.00 s; regime at this point valid" in eq1.note
    assert "placeholder" not in eq1.note


def test_a_placeholder_predictor_is_said_so() -> None:
    numbers = copy.deepcopy(NUMBERS)
    numbers["operating_point"]["predictor_is_placeholder"] = True
    frag = _fragment(numbers)
    note = {r.id: r.note for r in frag.rows}["eq1_printed_vs_derived"]
    assert note.endswith(f"; {report.PLACEHOLDER_NOTE}")
    assert "only MTN = 36.26 s is printed in the paper" in report.PLACEHOLDER_NOTE
    assert "operating point (placeholder predictor)" in frag.sections[0].markdown


def test_section_shows_the_derivation_and_the_worked_example() -> None:
    (section,) = _fragment().sections
    assert section.title == "Makespan model: Eq. 9 and Eq. 1 against their chains"
    md = section.markdown
    assert "  printed vs derived (h = 1, sum P_X = 1): agrees" in md
    assert "DISAGREES: printed - derived = -p_NCF*X" in md
    assert "preemptive, both" not in md  # only the two printed equations are shown
    # ratio printed / chain = (P_TP + P_NCS) / (P_TP + P_NCS + P_NCF) = 0.4 / 0.6
    assert "(ratio 0.9375 = 0.4000 / 0.6000)" in md
    assert "Both validity conditions hold at this point" in md
    assert "reactive 2.00 s (2.0 %), preemptive 2.00 s (3.2 %)" in md


def test_the_swap_points_at_its_decision() -> None:
    md = _fragment().sections[0].markdown
    link = "../docs/decisions/0021-paper-swaps-p-s-and-p-f.md"
    assert f"see [decision 0021]({link})" in md and "NOTES.md" not in md
    # results.md lives in paper_figures/: the link resolves from there
    assert (PROJECT_ROOT / "paper_figures" / link).resolve().is_file()


def test_a_failed_validity_condition_is_named() -> None:
    numbers = copy.deepcopy(NUMBERS)
    numbers["operating_point"]["mtn_s"] = 45.0
    numbers["preemptive"].update(regime="mtn_ge_mts", derived_s=66.0)
    md = _fragment(numbers).sections[0].markdown
    assert "**The paper's own validity condition fails here:** MTN (45.00 s) ≥ MTS (40.00 s)." in md
    assert "regime `mtn_ge_mts`): derived 66.00 s instead of 64.00 s" in md


def test_the_section_is_second_in_the_table() -> None:
    assert [m.__name__ for m in SECTIONS[:2]] == [
        "preempt.report.experiment_stats",
        "preempt.report.makespan",
    ]
