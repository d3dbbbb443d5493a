"""The zoo's per-day rows and section, from small hand-written metrics of stage zoo."""

from __future__ import annotations

from builders import zoo_metrics, zoo_metrics_with_days

from preempt.report import zoo


def test_the_best_detector_per_day_and_its_gap() -> None:
    frag = zoo.fragment({"zoo": zoo_metrics_with_days()}, {})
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
    frag = zoo.fragment({"zoo": zoo_metrics_with_days()}, {})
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
    frag = zoo.fragment({"zoo": zoo_metrics()}, {})
    assert not [r for r in frag.rows if "day" in r.id or "gap" in r.id]
    assert len(frag.sections) == 1
