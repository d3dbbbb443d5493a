"""The ablation rows and table, built from small hand-written summary and comparison dicts."""

from __future__ import annotations

from typing import Any

from preempt.report import ablation

PARAMS = {
    "ablation": {
        "name": "ci",
        "max_attempts": 16,
        "val_fraction": 0.25,
        "stream": {"max_epochs": 2},
        "windows": {"max_epochs": 1},
    }
}
BUDGET = (
    "budget `ablation=ci`: 16 training attempts (val fraction 0.25), stream <= 2 epochs, "
    "windows <= 1, early stopping on val/loss"
)


def _paired(diff: float | None, p: float | None) -> dict[str, Any]:
    return {
        "seeds": [0, 1],
        "baseline_mean": 56.1,
        "baseline_sd": 10.6,
        "alternative_mean": 69.71,
        "alternative_sd": 15.1,
        "diff_mean": diff,
        "diff_sd": 15.6,
        "paired_t_p": p,
    }


def _metrics() -> dict[str, Any]:
    comparison = {
        "id": "sampling",
        "baseline": "paper_stream",
        "alternative": "paper_windows",
        "metrics": {
            "val_eq1_preemptive_s": _paired(13.6, 0.27),
            "val_attempt_auc": _paired(None, None),  # undefined: no row
        },
    }
    configurations = [
        {"config": "paper_stream", "seeds": 2, "val_loss_mean": 0.5, "val_loss_sd": 0.01},
        {"config": "paper_windows", "seeds": 1, "val_loss_mean": 0.61234, "val_loss_sd": None},
    ]
    return {
        "ablation_comparison": {"ablation": "ci", "comparisons": [comparison]},
        "ablation_summary": {"configurations": configurations, "jobs": []},
    }


def test_a_comparison_with_a_difference_is_a_row_with_its_paired_statistics() -> None:
    (row,) = ablation.fragment(_metrics(), PARAMS).rows
    assert row.id == "ablation_sampling_makespan_diff_s"
    assert row.quantity == (
        "Eq. 1 preemptive makespan on the validation attempts: paper_windows - paper_stream"
    )
    assert row.paper is None and row.reproduced == 13.6 and row.unit == "s"
    assert row.note == (
        "paired over seeds [0, 1]: difference SD 15.6, paired t p = 0.27; paper_stream "
        "56.1 ± 10.6, paper_windows 69.71 ± 15.1 (mean ± SD over seeds); " + BUDGET
    )


def test_the_section_tables_the_reported_metrics_per_arm() -> None:
    (section,) = ablation.fragment(_metrics(), PARAMS).sections
    assert section.title == "Training ablation (stage ablation)"
    assert section.markdown.startswith(
        "Mean ± SD over seeds at each job's best validation checkpoint; " + BUDGET + ". "
    )
    table = section.markdown.split("\n\n", 1)[1]
    assert table == (
        "| configuration | seeds | val_loss |\n"
        "| --- | --- | --- |\n"
        "| paper_stream | 2 | 0.5 ± 0.01 |\n"
        "| paper_windows | 1 | 0.6123 |\n"
    )


def test_the_table_quotes_no_seconds_even_where_a_summary_has_them() -> None:
    """Seconds are the timings record's (decision 0040): an older summary with the arms'
    fit seconds still gives a table without them."""
    metrics = _metrics()
    for c in metrics["ablation_summary"]["configurations"]:
        c |= {"fit_wall_s_mean": 40.5, "fit_wall_s_sd": 1.0}
    (section,) = ablation.fragment(metrics, PARAMS).sections
    assert "fit_wall_s" not in section.markdown and "40.5" not in section.markdown
