"""fig_calibration: reliability diagrams from a crossfit stage's metrics (synthetic traces)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from preempt.analysis import calibration, oof
from preempt.analysis.select import Traces
from preempt.figures import calibration as fig
from preempt.figures.print_size import measure_pdf, print_problems
from preempt.figures.style import (
    MAX_HEIGHT_IN,
    MIN_FONT_PT,
    PRINT_WIDTHS,
    FigureInputError,
    Style,
)
from preempt.figures.uncertainty import wilson
from preempt.stages.crossfit_eval import calibration_report


def _metrics() -> dict[str, Any]:
    rng = np.random.default_rng(0)
    lengths = rng.integers(5, 30, 40)
    success = np.arange(40) % 2 == 0
    z = np.concatenate(
        [rng.normal(0.6 - 1.2 * s, 1, k) for s, k in zip(success, lengths, strict=True)]
    )
    p = calibration.sigmoid(3 * z)
    traces = Traces(
        probs=np.column_stack([1 - p, p]),
        step_time_s=np.concatenate([np.arange(k) + 1.0 for k in lengths]),
        offsets=np.concatenate([[0], np.cumsum(lengths)]).astype(np.int64),
        success=success,
        duration_s=np.full(40, 30.0),
        attempt_ids=np.arange(40),
    )
    data = oof.OutOfFold(traces=traces, fold=np.arange(40) % 4, header={})
    settings = {"methods": list(calibration.METHODS), "weighting": "attempt", "bins": 10}
    report = calibration_report(data, settings)
    return {"model": "paper_fcn", "attempts": 40, "folds": 4, "calibration": report}


def test_calibration_figure_is_reproducible_and_prints_at_double_width(tmp_path: Path) -> None:
    path = tmp_path / "crossfit.json"
    path.write_text(json.dumps(_metrics()))
    style = Style(dpi=60, formats=("png", "pdf"), font_size=8)
    a = fig.draw("fig_calibration", {"crossfit": path}, tmp_path / "a", style, {})
    b = fig.draw("fig_calibration", {"crossfit": path}, tmp_path / "b", style, {})
    for fmt in ("png", "pdf"):
        assert a[fmt].read_bytes() == b[fmt].read_bytes(), fmt
    size = measure_pdf(a["pdf"])
    assert not print_problems(size, PRINT_WIDTHS["double"], MIN_FONT_PT)
    assert a["png"].stat().st_size > 10_000  # a real picture


def test_calibration_figure_refuses_metrics_without_calibration(tmp_path: Path) -> None:
    path = tmp_path / "crossfit.json"
    path.write_text(json.dumps({"model": "x"}))
    with pytest.raises(FigureInputError, match="calibration"):
        fig.draw("fig_calibration", {"crossfit": path}, tmp_path / "a", Style(), {})
    with pytest.raises(FigureInputError, match="crossfit=PATH"):
        fig.draw("fig_calibration", {}, tmp_path / "a", Style(), {})


def test_more_models_add_rows_of_scores_and_still_print_at_double_width(tmp_path: Path) -> None:
    one, two = tmp_path / "a.json", tmp_path / "b.json"
    one.write_text(json.dumps(_metrics()))
    two.write_text(json.dumps({**_metrics(), "model": "gru"}))
    style = Style(dpi=60, formats=("png", "pdf"), font_size=8)
    alone = fig.draw("fig_calibration", {"crossfit": one}, tmp_path / "alone", style, {})
    both = fig.draw(
        "fig_calibration", {"crossfit": one, "crossfit_gru": two}, tmp_path / "both", style, {}
    )
    size = measure_pdf(both["pdf"])
    assert not print_problems(size, PRINT_WIDTHS["double"], MIN_FONT_PT)
    assert size.height_in > measure_pdf(alone["pdf"]).height_in + 1  # the row of scores
    assert size.height_in <= MAX_HEIGHT_IN


def test_each_bin_counts_its_attempts_and_carries_a_wilson_interval() -> None:
    """A bin's n is its share of the attempt weight times the attempts (the windows of
    one attempt are not independent), and a smaller n gives a wider interval."""
    reliability = {
        "mean_p": [0.05, 0.5, None],
        "observed": [0.1, 0.5, None],
        "weight": [0.2, 0.8, 0.0],
    }
    rows = fig.bins(reliability, 50)
    assert rows == [(0.05, 0.1, 10.0), (0.5, 0.5, 40.0)]  # the empty bin left out
    (lo10, hi10), (lo40, hi40) = (wilson(o * n, n) for _, o, n in [rows[0], (0, 0.1, 40.0)])
    assert lo10 < 0.1 < hi10 and hi10 - lo10 > hi40 - lo40
    assert wilson(0, 10)[0] == 0.0 and 0.0 < wilson(0, 10)[1] < 0.35
