"""The cross-fitting rows and section, built from small hand-written metrics of stage crossfit."""

from __future__ import annotations

import copy
from typing import Any

import pytest

from preempt.report import (
    SECTIONS,
    crossfit,
    crossfit_extra,
    crossfit_pretrain,
    sim_calibration,
    zoo,
)

BUDGET = {"train": {"max_attempts": 24, "trainer": {"max_epochs": 2}}}
PARAMS: dict[str, Any] = {"zoo": {"crossfit": {"budget": BUDGET}}}


def _scores(brier: float, ece: float) -> dict[str, Any]:
    level = {"brier": brier, "log_loss": 0.7, "ece": ece, "reliability": {}}
    return {"window": level, "attempt": {**level, "brier": brier - 0.01, "ece": ece + 0.01}}


def _calibrator(method: str, slope: float = 1.0, intercept: float = 0.0) -> dict[str, Any]:
    knots = [0.1, 0.5, 0.9] if method == "isotonic" else []
    return {
        "method": method,
        "slope": slope,
        "intercept": intercept,
        "knots_x": knots,
        "knots_y": knots,
    }


def _fold(train: int) -> dict[str, Any]:
    return {"held_out_attempts": 10, "train_attempts": train, "val_attempts": 6}


def _metrics() -> dict[str, Any]:
    """A 3-fold cross-fit with the identity and two calibrators, as the stage writes it."""
    return {
        "model": "paper_fcn",
        "folds": 3,
        "seed": 7,
        "attempts": 30,
        "failures": 12,
        "windows": 4000,
        "fold": [_fold(18), _fold(18), _fold(17)],
        "oof": {"window_auc": 0.61, "attempt_auc": 0.66},
        "calibration": {
            "weighting": "attempt",
            "bins": 10,
            "identity": {
                "calibrator": _calibrator("identity"),
                "cross_fitted": _scores(0.25, 0.18),
            },
            "temperature": {
                "calibrator": _calibrator("temperature", slope=0.5),
                "cross_fitted": _scores(0.24, 0.12),
            },
            "isotonic": {
                "calibrator": _calibrator("isotonic"),
                "cross_fitted": _scores(0.22, 0.15),
            },
        },
    }


def test_the_attempt_row_and_one_brier_and_ece_row_per_method() -> None:
    rows = crossfit.fragment({"crossfit": _metrics()}, PARAMS).rows
    assert [(r.id, r.reproduced) for r in rows] == [
        ("crossfit_oof_attempts", 30),
        ("crossfit_brier_window_raw", 0.25),
        ("crossfit_ece_window_raw", 0.18),
        ("crossfit_brier_window_temperature", 0.24),
        ("crossfit_ece_window_temperature", 0.12),
        ("crossfit_brier_window_isotonic", 0.22),
        ("crossfit_ece_window_isotonic", 0.15),
    ]
    assert all(r.paper is None for r in rows)
    assert [r.unit for r in rows] == ["count"] + ["1"] * 6
    attempts = rows[0]
    assert attempts.note.startswith(
        "paper_fcn, 3 outcome-stratified folds (seed 7), 12 failures, 4000 windows; "
    )
    raw, temp_ece = rows[1], rows[4]
    assert raw.quantity == "out-of-fold Brier score of paper_fcn's raw P(failure), per window"
    assert raw.note.startswith("no calibrator; attempt weighting; lower is better; ")
    assert temp_ece.note.startswith(
        "calibrator cross-fitted over the folds; attempt weighting, 10 bins; "
    )
    caveat = "CI-sized fold models (zoo.crossfit.budget): the machinery, not a detector"
    assert all(r.note.endswith(caveat) for r in rows)


def test_the_section_says_the_fold_models_are_ci_sized_stand_ins() -> None:
    (section,) = crossfit.fragment({"crossfit": _metrics()}, PARAMS).sections
    assert section.title == "Cross-fitting and calibration (stage crossfit@paper_fcn)"
    text = section.markdown
    assert (
        "Out-of-fold AUC 0.610 per window, 0.660 per attempt (training seconds: docs/timings.md)."
    ) in text
    assert (
        "The fold models are CI-sized stand-ins (zoo.crossfit.budget: train.max_attempts 24, "
        "train.trainer.max_epochs 2; each fold model trained on 17–18 attempts (6 more for "
        "its checkpoint)), not the paper-size detector of the train stage: these "
        "numbers show the cross-fitting and calibration machinery at work, not a detector "
        "to report."
    ) in text
    table = [line for line in text.splitlines() if line.startswith("| ") and "0." in line]
    assert table == [
        "| raw | 0.2500 | 0.1800 | 0.7000 | 0.2400 | 0.1900 | unchanged |",
        "| temperature | 0.2400 | 0.1200 | 0.7000 | 0.2300 | 0.1300 | T = 2 |",
        "| isotonic | 0.2200 | 0.1500 | 0.7000 | 0.2100 | 0.1600 | 3 knots |",
    ]


def test_without_a_budget_the_fold_models_are_not_called_stand_ins() -> None:
    metrics = copy.deepcopy(_metrics())
    metrics["fold"] = [_fold(150)] * 3
    params = {"zoo": {"crossfit": {"budget": {}}}}
    frag = crossfit.fragment({"crossfit": metrics}, params)
    text = frag.sections[0].markdown
    assert "stand-in" not in text and "CI-sized" not in text
    assert (
        "The fold models are trained as the zoo trains paper_fcn (zoo.crossfit.budget is "
        "empty; each fold model trained on 150 attempts (6 more for its checkpoint))."
    ) in text
    assert frag.rows[0].note.endswith("fold models trained as the zoo trains the model")


def test_a_platt_calibrator_is_shown_by_its_slope_and_intercept() -> None:
    metrics = copy.deepcopy(_metrics())
    platt = _calibrator("platt", slope=0.924, intercept=-0.61)
    metrics["calibration"]["platt"] = {"calibrator": platt, "cross_fitted": _scores(0.23, 0.09)}
    frag = crossfit.fragment({"crossfit": metrics}, PARAMS)
    assert frag.rows[-2].id == "crossfit_brier_window_platt"
    assert frag.rows[-1].reproduced == pytest.approx(0.09)
    assert frag.sections[0].markdown.splitlines()[-1].endswith("| a = 0.924, b = -0.61 |")


def test_the_section_sits_between_the_zoo_and_the_simulator() -> None:
    """zoo, crossfit, crossfit_extra, crossfit_pretrain, then the simulator; the ablations'
    keys are not `crossfit_NAME` keys, which the comparison would take for a zoo model's
    cross-fit."""
    assert crossfit.KEY == "crossfit"
    assert SECTIONS.index(crossfit) == SECTIONS.index(zoo) + 1
    assert SECTIONS.index(crossfit_extra) == SECTIONS.index(crossfit) + 1
    assert SECTIONS.index(crossfit_pretrain) == SECTIONS.index(crossfit_extra) + 1
    assert SECTIONS.index(crossfit_pretrain) + 1 == SECTIONS.index(sim_calibration)
    for ablation in (crossfit_extra, crossfit_pretrain):
        assert not ablation.KEY.startswith(f"{crossfit.KEY}_")


def test_more_cross_fits_get_a_comparison_with_the_lowest_brier_method() -> None:
    """Inputs crossfit_NAME beside crossfit: one line per model, its lowest-Brier method;
    the rows stay the reference's."""
    gru = copy.deepcopy(_metrics())
    gru["model"], gru["oof"]["window_auc"] = "gru", 0.71
    gru["calibration"]["temperature"]["cross_fitted"] = _scores(0.20, 0.05)
    frag = crossfit.fragment({"crossfit": _metrics(), "crossfit_gru": gru}, PARAMS)
    assert [r.id for r in frag.rows] == [
        r.id for r in crossfit.fragment({"crossfit": _metrics()}, PARAMS).rows
    ]
    table = frag.sections[1].markdown.splitlines()
    fcn_line = next(line for line in table if line.startswith("| paper_fcn |"))
    gru_line = next(line for line in table if line.startswith("| gru |"))
    assert fcn_line.endswith("| isotonic |") and "0.610" in fcn_line
    assert gru_line.endswith("| temperature |") and "0.710" in gru_line
    assert "0.200 / 0.050" in gru_line


def test_one_cross_fit_has_no_comparison() -> None:
    assert len(crossfit.fragment({"crossfit": _metrics()}, PARAMS).sections) == 1
