"""The pretraining ablation's rows and section, from hand-written metrics of stage
crossfit_pretrain."""

from __future__ import annotations

from typing import Any

from preempt.report import crossfit_pretrain


def _value(v: float, lo: float, hi: float) -> dict[str, Any]:
    return {"value_s": v, "ci_s": [lo, hi], "undefined_replicates": 0}


def _part(n: int, base: float, pre: float, diff: tuple[float, float, float]) -> dict[str, Any]:
    return {
        "attempts": n,
        "base": {"eq1": _value(base, base - 5, base + 5), "replay": _value(base, 0, 1)},
        "pretrained": {"eq1": _value(pre, pre - 5, pre + 5), "replay": _value(pre, 0, 1)},
        "pretrained_minus_base": {"eq1": _value(*diff), "replay": _value(2.0, 0.5, 3.5)},
    }


METRICS = {
    "model": "khanna_fcn",
    "folds": 5,
    "pretrain": {
        "source": "data/sim/raw",
        "sim_attempts": 250,
        "sim_successes": 125,
        "epochs": 60,
        "best_epoch": 41,
        "val_window_auc": 0.97,
    },
    "oof": {"base": {"window_auc": 0.815}, "pretrained": {"window_auc": 0.79}},
    "training": _part(249, 56.8, 59.0, (2.2, 0.4, 4.1)),
    "verification": _part(241, 74.0, 73.0, (-1.0, -6.0, 4.0)),
}


def test_the_rows_and_their_verdicts() -> None:
    frag = crossfit_pretrain.fragment({"pretrain": METRICS}, {})
    rows = {r.id: r for r in frag.rows}
    assert list(rows) == [
        "pretrain_sim_attempts",
        "pretrain_oof_window_auc",
        "pretrain_vs_base_oof_eq1_s",
        "pretrain_vs_base_eq1_s",
    ]
    assert rows["pretrain_sim_attempts"].reproduced == 250
    assert "60 epochs there, best at 41" in rows["pretrain_sim_attempts"].note
    assert rows["pretrain_oof_window_auc"].reproduced == 0.79
    assert "from scratch 0.815" in rows["pretrain_oof_window_auc"].note
    assert "slower, the interval above 0" in rows["pretrain_vs_base_oof_eq1_s"].note
    assert "not distinguishable" in rows["pretrain_vs_base_eq1_s"].note
    assert "replay 2.0 s [0.5, 3.5]" in rows["pretrain_vs_base_eq1_s"].note
    (section,) = frag.sections
    assert "| Eq. 1 from scratch (s) | Eq. 1 pretrained (s) | pretrained − from scratch" in (
        section.markdown
    )
    assert "| verification | 241 | 74.0 [69.0, 79.0] | 73.0 [68.0, 78.0] | -1.0 |" in (
        section.markdown
    )
    assert "60 epochs there, best at 41" in section.markdown
    assert " s)" not in section.markdown.split("|")[0]  # no seconds: the timings table's
