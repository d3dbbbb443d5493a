"""fig_day_shift: the best detector per day since training, its training score at day 0."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import matplotlib.pyplot as plt
import pytest
from builders import zoo_metrics_with_days

from preempt.figures import day_shift
from preempt.figures.print_size import measure_pdf, print_problems
from preempt.figures.style import MAX_HEIGHT_IN, MIN_FONT_PT, PRINT_WIDTHS, FigureInputError, Style


def test_the_series_are_the_days_since_training() -> None:
    lines = day_shift.series(zoo_metrics_with_days())
    assert lines["best"] == [(4, 70.0, 60.0, 85.0), (7, 90.0, 75.0, float("inf"))]
    assert [p[0] for p in lines["reference"]] == [4, 7]


def test_it_prints_at_single_column_width_the_same_twice(
    tmp_path: Path, readable_png: Callable[[Path], None]
) -> None:
    style = Style(dpi=50, formats=("png", "pdf"))
    a = day_shift.make(zoo_metrics_with_days(), tmp_path / "a", style)
    b = day_shift.make(zoo_metrics_with_days(), tmp_path / "b", style)
    assert all(a[f].read_bytes() == b[f].read_bytes() for f in a)
    readable_png(a["png"])
    size = measure_pdf(a["pdf"])
    assert not print_problems(size, PRINT_WIDTHS["single"], MIN_FONT_PT, MAX_HEIGHT_IN)
    plt.close("all")


def test_without_a_best_detector_the_reference_is_drawn_alone(tmp_path: Path) -> None:
    metrics = {**zoo_metrics_with_days(), "best": None}
    assert list(day_shift.series(metrics)) == ["reference"]
    day_shift.make(metrics, tmp_path / "fig", Style(dpi=50, formats=("png", "pdf")))
    plt.close("all")


def test_metrics_without_days_are_refused() -> None:
    metrics = zoo_metrics_with_days()
    del metrics["recording_days"]
    with pytest.raises(FigureInputError, match="recording days"):
        day_shift.series(metrics)
