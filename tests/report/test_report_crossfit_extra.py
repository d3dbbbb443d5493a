"""The extra-data ablation's rows and section, from hand-written metrics of stage
crossfit_extra."""

from __future__ import annotations

from typing import Any

from preempt.report import crossfit_extra


def _value(v: float, lo: float, hi: float) -> dict[str, Any]:
    return {"value_s": v, "ci_s": [lo, hi], "undefined_replicates": 0}


def _part(n: int, base: float, extra: float, diff: tuple[float, float, float]) -> dict[str, Any]:
    return {
        "attempts": n,
        "base": {"eq1": _value(base, base - 5, base + 5), "replay": _value(base, 0, 1)},
        "extra": {"eq1": _value(extra, extra - 5, extra + 5), "replay": _value(extra, 0, 1)},
        "extra_minus_base": {"eq1": _value(*diff), "replay": _value(-1.0, -2.0, 0.5)},
    }


METRICS = {
    "model": "khanna_fcn",
    "folds": 5,
    "extra": {
        "experiment": "preemptive",
        "selection": "not preempted by the experiment's recorded detector, full window",
        "attempts": 176,
        "successes": 118,
        "failures": 58,
    },
    "oof": {"base": {"window_auc": 0.815}, "extra": {"window_auc": 0.83}},
    "training": _part(249, 56.8, 54.0, (-2.8, -5.0, -0.5)),
    "verification": _part(241, 74.0, 75.0, (1.0, -4.0, 6.0)),
}


def test_the_rows_and_their_verdicts() -> None:
    frag = crossfit_extra.fragment({"extra_data": METRICS}, {})
    rows = {r.id: r for r in frag.rows}
    assert list(rows) == [
        "extra_data_attempts",
        "extra_data_oof_window_auc",
        "extra_data_vs_base_oof_eq1_s",
        "extra_data_vs_base_eq1_s",
    ]
    assert rows["extra_data_attempts"].reproduced == 176
    assert "58 failures" in rows["extra_data_attempts"].note
    assert "caught failures are missing" in rows["extra_data_attempts"].note
    assert rows["extra_data_oof_window_auc"].reproduced == 0.83
    assert "without them 0.815" in rows["extra_data_oof_window_auc"].note
    assert "faster, the interval below 0" in rows["extra_data_vs_base_oof_eq1_s"].note
    assert "not distinguishable" in rows["extra_data_vs_base_eq1_s"].note
    (section,) = frag.sections
    assert "| training | 249 | 56.8 [51.8, 61.8] | 54.0 [49.0, 59.0] | -2.8 |" in section.markdown
    assert "differences paired." in section.markdown and "Training cost" not in section.markdown
