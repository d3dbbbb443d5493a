"""fig_threshold: one y range for both panels, curves leaving it named, markers visible."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure
from PIL import Image

from preempt.figures import threshold
from preempt.figures.style import DOUBLE_COLUMN_IN, Style

THRESHOLDS = [0.5, 0.6, 0.7, 0.8, 0.9, 1.0]


def _model(values: list[float], period: int = 1) -> dict[str, Any]:
    return {
        "decision_period": period,
        "curves": {
            "thresholds": THRESHOLDS,
            "verification_offset0_s": values,
            "training_cv_s": [v - 10 for v in values],
        },
        "paper_rule": {"threshold": 0.9, "verification_s": values[4]},
        "cv_rule": {"threshold": 0.8, "verification_s": values[3], "start_offset_samples": 0},
    }


CURVES = {
    "reference": "paper_fcn",
    "models": {
        "paper_fcn": _model([95.0, 90.0, 80.0, 75.0, 74.0, 90.0]),
        "gru": _model([300.0, 860.0, 150.0, 100.0, 98.0, 103.0], period=25),
    },
    "best": {"model": "paper_fcn", "rule": "paper", "threshold": 0.9, "verification_eq1_s": 74.0},
}


def test_off_scale_curve_is_named_and_points_stay_visible(tmp_path: Path, monkeypatch) -> None:
    drawn: list[Figure] = []
    monkeypatch.setattr(threshold, "save_figure", lambda fig, out, style: drawn.append(fig) or {})
    bounds = {"reactive": (103.0, "1 s step"), "oracle": (48.0, "1 s step")}
    threshold.make(CURVES, 83.4, bounds, tmp_path / "t", Style())
    (ax, bx, *_) = drawn[0].axes
    top = ax.get_ylim()[1]
    assert bx.get_ylim()[1] == top and top >= 1.1 * 103.0  # shared, over every left value
    texts = " ".join(t.get_text() for t in bx.texts)
    assert "GRU above" in texts and "peak 860 s at θ 0.60" in texts  # leaves: said so
    assert "paper's FCN" not in texts  # stays in range: not named
    legend = [t.get_text() for t in drawn[0].axes[2].get_legend().get_texts()]
    assert "ours at θ 0.90" in legend and any(s.startswith("best of zoo") for s in legend)
    assert not any("paper_fcn" in s for s in legend)  # printed names, not config names
    # the ours-at-0.90 circle is hollow and larger than the star drawn on top of it
    circle = next(c for c in ax.collections if c.get_label() == "ours at θ 0.90")
    star = next(c for c in ax.collections if c.get_label().startswith("best of zoo"))
    assert np.allclose(circle.get_facecolor()[:, 3], 0.0)
    assert circle.get_sizes()[0] > star.get_sizes()[0] and star.get_zorder() > circle.get_zorder()


def test_png_at_double_column_width(tmp_path: Path) -> None:
    style = Style(dpi=60, formats=("png",))
    out = threshold.make(CURVES, None, {}, tmp_path / "t", style)
    assert Image.open(out["png"]).size[0] / style.dpi <= DOUBLE_COLUMN_IN + 0.02


def test_cross_fitted_entries_are_named_and_left_out_of_the_right_panel() -> None:
    """NAME@DEPLOYED (the zoo's cross-fitted rows) prints as `name, deployed` and is not
    a line of its own: fifteen lines and their off-scale notes overflowed the page."""
    name = threshold.model_name
    assert name("paper_fcn@ensemble") == f"{name('paper_fcn')}, ensemble"
    models = {"paper_fcn": 1, "paper_fcn@ensemble": 2, "gru": 3, "gru@refit": 4}
    assert list(threshold.single_models(models)) == ["paper_fcn", "gru"]
