"""The zoo's per-day rows and section, from small hand-written metrics of stage zoo."""

from __future__ import annotations

from typing import Any

from preempt.report import zoo
from tests.report.test_report_zoo import _metrics

DAYS = {"2022-09-13": (70.0, 60.0, 85.0), "2022-09-16": (90.0, 75.0, None)}


def _verdict(value: float, lo: float, hi: float | None, vs: float) -> dict[str, Any]:
    def part(v: float, ci: list[float | None]) -> dict[str, Any]:
        return {"value_s": v, "ci_s": ci, "undefined_replicates": 0}

    return {
        "attempts": 30,
        "eq1": part(value, [lo, hi]),
        "replay": part(value, [lo, hi]),
        "vs_paper_rule": {"eq1": part(vs, [vs - 3, vs + 3]), "replay": part(vs, [vs - 3, vs + 3])},
    }


def _with_days() -> dict[str, Any]:
    m = _metrics()
    for entry in m["models"].values():
        for key, vs in (("paper_rule", 0.0), ("cv_rule", -2.0)):
            per_day = {d: _verdict(v, lo, hi, vs) for d, (v, lo, hi) in DAYS.items()}
            pooled = _verdict(75.0, 65.0, 85.0, vs)
            del pooled["attempts"]
            entry[key]["verification_intervals"] = {**pooled, "per_day": per_day}
    m["recording_days"] = {
        "definition": "calendar date of the attempt's start time in the lab's local time",
        "lab_utc_offset_h": -6.0,
        "training": {"2022-09-09": 250},
        "verification": {"2022-09-13": 30, "2022-09-16": 30},
        "days_since_training": {"2022-09-13": 4, "2022-09-16": 7},
    }
    m["best_vs_paper_rule_per_day"] = {
        "reference": {"model": "paper_fcn", "rule": "paper"},
        "days": {"2022-09-13": _verdict(-4.0, -9.0, 1.0, 0.0)},  # its eq1 part is the diff
    }
    summary = {"value_s": 61.0, "ci_s": [55.0, 67.0], "undefined_replicates": 0}
    m["best_training_vs_verification"] = {
        "model": "paper_fcn",
        "rule": "cv",
        "training": {"eq1": summary},
        "verification": {"eq1": {**summary, "value_s": 65.0, "ci_s": [58.0, 74.0]}},
        "difference": {"eq1": {**summary, "value_s": 4.0, "ci_s": [-5.0, 13.0]}},
    }
    return m


def test_the_best_detector_per_day_and_its_gap() -> None:
    frag = zoo.fragment({"zoo": _with_days()}, {})
    rows = {r.id: r for r in frag.rows}
    days = [i for i in rows if i.startswith("verification_day_eq1_s@")]
    assert days == ["verification_day_eq1_s@2022-09-13", "verification_day_eq1_s@2022-09-16"]
    first = rows["verification_day_eq1_s@2022-09-13"]
    assert first.reproduced == 70.0
    assert "30 attempts, 4 days after the training day" in first.note
    assert "[60.0, 85.0]" in first.note
    assert (
        "minus paper_fcn with the paper's rule that day (paired) -4.0 s [-9.0, 1.0]" in first.note
    )
    second = rows["verification_day_eq1_s@2022-09-16"].note
    assert "[75.0, —]" in second and "minus" not in second  # infinite upper end; no pair
    gap = rows["train_cv_vs_verification_gap_s"]
    assert gap.reproduced == 4.0
    assert "positive = verification slower" in gap.note and "[-5.0, 13.0]" in gap.note


def test_the_section_gives_every_verification_row_per_day() -> None:
    frag = zoo.fragment({"zoo": _with_days()}, {})
    text = next(s.markdown for s in frag.sections if "per recording day" in s.title)
    assert "UTC-6 h" in text and "2022-09-09 (n 250)" in text
    assert "2022-09-13 (+4 d, n 30)" in text
    lines = [line for line in text.splitlines() if line.startswith("| ")][1:]
    assert [line.split(" | ")[0] for line in lines] == [
        "| best detector",  # paper_fcn cv
        "| reference, paper's rule",
        "| best of gru",  # paper_fcn's best is its cv rule, listed already
        "| best detector − paper_fcn paper's rule (paired)",
    ]
    assert lines[-1].endswith("| -4.0 [-9.0, 1.0] | — |")
    assert "70.0 [60.0, 85.0]; Δ -2.0 [-5.0, 1.0]" in lines[0]
    assert "Δ" not in lines[1]


def test_metrics_without_days_give_no_day_rows() -> None:
    frag = zoo.fragment({"zoo": _metrics()}, {})
    assert not [r for r in frag.rows if "day" in r.id or "gap" in r.id]
    assert len(frag.sections) == 1
