"""fig_threshold: one y range for A and B, curves leaving it named, every point of C with
its interval from zoo.json, plain words only."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
from matplotlib.collections import LineCollection, PolyCollection
from matplotlib.colors import to_rgb
from matplotlib.figure import Figure
from PIL import Image

from preempt.figures import threshold
from preempt.figures.style import DOUBLE_COLUMN_IN, FigureInputError, Style

THRESHOLDS = [0.5, 0.6, 0.7, 0.8, 0.9, 1.0]
PERIOD_S = 0.02


def _model(values: list[float], period: int = 1) -> dict[str, Any]:
    return {
        "decision_period": period,
        "curves": {
            "thresholds": THRESHOLDS,
            "verification_offset0_s": values,
            "training_cv_s": [v - 10 for v in values],
            "verification_offset0_band_s": {
                "lo": [v - 8 for v in values],
                "hi": [v + 12 for v in values[:-1]] + [None],  # the last: infinite
                "confidence": 0.9,
                "replicates": 200,
            },
        },
        "paper_rule": {"threshold": 0.9, "verification_s": values[4], "start_offset_samples": 0},
        "cv_rule": {"threshold": 0.8, "verification_s": values[3], "start_offset_samples": 150},
    }


CURVES = {
    "reference": "paper_fcn",
    "models": {
        "paper_fcn": _model([95.0, 90.0, 80.0, 75.0, 74.0, 90.0]),
        "gru": _model([300.0, 860.0, 150.0, 100.0, 98.0, 103.0], period=25),
        "paper_fcn@ensemble": _model([93.0, 88.0, 79.0, 76.0, 77.0, 91.0]),
        "gru@ensemble": _model([250.0, 700.0, 140.0, 96.0, 95.0, 101.0]),
    },
}


def _intervals(value: float) -> dict[str, Any]:
    return {"verification_intervals": {"eq1": {"value_s": value, "ci_s": [value - 9, value + 11]}}}


ZOO = {
    "models": {
        name: {rule: _intervals(m[rule]["verification_s"]) for rule in ("paper_rule", "cv_rule")}
        for name, m in threshold.single_models(CURVES["models"]).items()
    },
    "best": {
        "model": "paper_fcn@ensemble",
        "threshold": 0.9,
        "start_offset_samples": 0,
        "verification_eq1_s": 77.0,
        "verification_eq1_ci_low_s": 64.0,
        "verification_eq1_ci_high_s": 92.0,
    },
    "best_vs_paper_rule": {"eq1": {"value_s": 2.7, "ci_s": [-3.1, 8.0]}},
}
BOUNDS = {"reactive": (103.0, "1 s step"), "oracle": (48.0, "1 s step")}


def _drawn(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, zoo: dict[str, Any]) -> Figure:
    drawn: list[Figure] = []
    monkeypatch.setattr(threshold, "save_figure", lambda fig, out, style: drawn.append(fig) or {})
    threshold.make(CURVES, zoo, (83.4, 71.3, 96.1), BOUNDS, tmp_path / "t", Style(), PERIOD_S)
    return drawn[0]


def _texts(fig: Figure) -> str:
    return " ".join(t.get_text() for t in fig.findobj(lambda a: hasattr(a, "get_text")))


def test_off_scale_curve_is_named_and_points_carry_their_intervals(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    fig = _drawn(tmp_path, monkeypatch, ZOO)
    ax, bx, _, _, cx = fig.axes
    top = ax.get_ylim()[1]
    assert bx.get_ylim()[1] == top and top >= 1.1 * 103.0  # shared, over every A value
    notes = " ".join(t.get_text() for t in bx.texts)
    assert "GRU above" in notes and "peak 860 s at θ 0.60" in notes  # leaves: said so
    assert "paper's FCN" not in notes  # stays in range: not named
    labels = [t.get_text() for t in cx.get_yticklabels()]
    assert labels[0] == "paper's FCN, θ 0.90 from contact"
    assert "paper's FCN, CV-chosen θ 0.80, 3.0 s after contact" in labels
    assert "the zoo's choice: paper's FCN, fold ensemble, θ 0.90 from contact" in labels
    assert labels[-1] == "authors' detector, measured preemptive mean"
    # one interval per row, spanning zoo.json's: the first row is 74 s, 65 to 85 s
    bars = [c.get_segments()[0] for c in cx.collections if isinstance(c, LineCollection)]
    spans = [(round(float(b[0][0]), 6), round(float(b[1][0]), 6)) for b in bars]
    assert (65.0, 85.0) in spans and (71.3, 96.1) in spans and len(spans) == len(labels)
    assert "paired 95 % interval -3.1 to +8.0 s" in cx.get_xlabel()


def test_no_config_key_or_sample_count_on_the_page(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    text = _texts(_drawn(tmp_path, monkeypatch, ZOO))
    for jargon in ("paper_fcn", "samples", "+0", "every 25 steps", "@"):
        assert jargon not in text
    assert "GRU (decides every 0.5 s)" in text


def test_a_chosen_policy_is_named_from_its_fitted_record(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A stopping policy has no threshold: its row names the policy, not 'no threshold'."""
    record = {"kind": "stopping", "policy": {"horizon": "any", "commit_threshold": None,
              "calibrator": {"method": "isotonic"}}}  # fmt: skip
    best = {**ZOO["best"], "model": "gru@ensemble", "rule": "stop_cal", "threshold": None}
    zoo = {**ZOO, "best": best, "models": {**ZOO["models"], "gru@ensemble": {
        "policies": {"stop_cal": record}}}}  # fmt: skip
    labels = [t.get_text() for t in _drawn(tmp_path, monkeypatch, zoo).axes[-1].get_yticklabels()]
    assert "the zoo's choice: GRU, fold ensemble,\noptimal stopping, isotonic-calibrated" in labels
    assert not any("no threshold" in label for label in labels)
    missing = {**zoo, "best": {**best, "rule": "stop"}}
    with pytest.raises(FigureInputError, match="'stop' is not a policy of gru@ensemble"):
        _drawn(tmp_path, monkeypatch, missing)


def test_an_interval_of_another_run_is_refused(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    stale = {**ZOO, "models": {**ZOO["models"], "gru": {
        "paper_rule": _intervals(99.0), "cv_rule": _intervals(100.0)}}}  # fmt: skip
    with pytest.raises(FigureInputError, match="disagree on gru paper_rule"):
        _drawn(tmp_path, monkeypatch, stale)


def test_png_at_double_column_width(tmp_path: Path) -> None:
    style = Style(dpi=60, formats=("png",))
    out = threshold.make(CURVES, ZOO, None, {}, tmp_path / "t", style, PERIOD_S)
    width, height = Image.open(out["png"]).size
    assert width / style.dpi <= DOUBLE_COLUMN_IN + 0.02 and height / style.dpi <= 9.0


def test_cross_fitted_entries_are_left_out_of_the_curves() -> None:
    """NAME@DEPLOYED (the zoo's cross-fitted rows) is not a line of its own: fifteen
    lines and their off-scale notes overflowed the page; the chosen one is in C."""
    models = {"paper_fcn": 1, "paper_fcn@ensemble": 2, "gru": 3, "gru@refit": 4}
    assert list(threshold.single_models(models)) == ["paper_fcn", "gru"]
    assert np.isnan(threshold._y([None, 1.0])[0])


def _bands(ax: Any) -> list[Any]:
    return [c for c in ax.collections if isinstance(c, PolyCollection)]


def test_the_verification_curves_carry_their_bootstrap_band(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A: the reference model's band; B: the zoo's choice's (a cross-fitted choice drawn
    as a line of its own), both named with the data's confidence, light, edgeless."""
    fig = _drawn(tmp_path, monkeypatch, ZOO)
    ax, bx, ax_key, bx_key, _ = fig.axes
    (a_band,) = _bands(ax)
    (b_band,) = _bands(bx)
    top = ax.get_ylim()[1]
    ys = a_band.get_paths()[0].vertices[:, 1]
    assert np.isclose(ys.min(), 74.0 - 8) and ys.max() > top  # the infinite bound: off the top
    assert a_band.get_alpha() < 0.5 and not a_band.get_linewidth().any()
    assert np.allclose(a_band.get_facecolor()[0][:3], to_rgb(ax.get_lines()[0].get_color()))
    assert np.isclose(b_band.get_paths()[0].vertices[:, 1].min(), 76.0 - 8)  # the ensemble's
    keys = " ".join(t.get_text() for k in (ax_key, bx_key) for t in k.get_legend().get_texts())
    assert "verification set, 90 % episode bootstrap" in keys
    assert "the zoo's choice: paper's FCN, fold ensemble\n(90 % episode bootstrap)" in keys
    single = {**ZOO, "best": {**ZOO["best"], "model": "gru"}}
    bx = _drawn(tmp_path, monkeypatch, single).axes[1]
    (b_band,) = _bands(bx)
    assert np.isclose(b_band.get_paths()[0].vertices[:, 1].min(), 98.0 - 8)  # the GRU's


def test_curves_without_a_band_are_refused(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """An older zoo_curves.json (no band): refused, naming the key and the fix."""
    old = {**CURVES["models"]["paper_fcn"]}
    old["curves"] = {k: v for k, v in old["curves"].items() if k != "verification_offset0_band_s"}
    curves = {**CURVES, "models": {**CURVES["models"], "paper_fcn": old}}
    monkeypatch.setattr(threshold, "save_figure", lambda fig, out, style: {})
    with pytest.raises(FigureInputError, match="verification_offset0_band_s; rerun stage zoo"):
        threshold.make(curves, ZOO, None, BOUNDS, tmp_path / "t", Style(), PERIOD_S)
