"""fig_training_curves and fig_adoption_decision at print size, legends clear of the data."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from matplotlib.figure import Figure

from preempt.figures import adoption, training_curves
from preempt.figures.style import DOUBLE_COLUMN_IN, SINGLE_COLUMN_IN, Style


@pytest.fixture()
def drawn(monkeypatch: pytest.MonkeyPatch) -> list[Figure]:
    """The figures the modules would save (kept open to inspect)."""
    figs: list[Figure] = []
    for module in (adoption, training_curves):
        monkeypatch.setattr(module, "save_figure", lambda fig, out, style: figs.append(fig) or {})
    return figs


def test_training_curves_legend_is_under_the_panels(drawn: list[Figure], tmp_path: Path) -> None:
    epochs = np.arange(1, 31)
    curves = pd.DataFrame(
        {
            "epoch": epochs,
            "train/window_ce": 0.6 - 0.01 * epochs,
            "val/loss": 0.55 - 0.005 * epochs,
            "val/window_auc": 0.8 + 0.003 * epochs,
            "val/attempt_auc": 0.85 + 0.003 * epochs,
        }
    )
    training_curves.make(curves, 12, "val/loss", tmp_path / "t", Style())
    fig = drawn[0]
    assert fig.get_size_inches()[0] == pytest.approx(DOUBLE_COLUMN_IN)
    assert all(ax.get_legend() is None for ax in fig.axes)  # none inside a panel
    (legend,) = fig.legends
    labels = [t.get_text() for t in legend.get_texts()]
    assert "exported: epoch 12 (lowest validation loss)" in labels  # words, not val/loss
    assert len(labels) == len(set(labels)) == 5  # the epoch line once for both panels


def test_training_curves_give_every_series_its_own_swatch() -> None:
    looks = [(colour, ls) for *_, colour, ls in training_curves.SERIES]
    assert len(set(looks)) == len(looks)


def test_adoption_log_attempt_axis_and_clipped_interval_said(
    drawn: list[Figure], tmp_path: Path
) -> None:
    rng = np.random.default_rng(3)
    n = 60
    success = rng.random(n) < 0.5
    code = np.where(success, 1, -1) * np.where(rng.random(n) < 0.8, 1, -1)
    duration = np.where(success, 30.0, 70.0) + rng.normal(0, 3, n)
    table = pd.DataFrame(
        {
            "attempt_id": np.arange(n),
            "success": success,
            "code": code,
            "duration_s": duration,
            "decision_time_s": 0.4 * duration,
            "source": "ours",
            "set": "reactive",
        }
    )
    adoption.make(table, tmp_path / "a", Style(), seed=0)
    fig = drawn[0]
    assert fig.get_size_inches()[0] == pytest.approx(SINGLE_COLUMN_IN)
    top, bottom = fig.axes
    assert top.get_ylim()[0] >= 0.0 and bottom.get_xscale() == "log"
    assert bottom.get_ylim() == adoption.SAVING_LIMITS_S
    labels = [t.get_text() for t in bottom.get_legend().get_texts()]
    assert any(s.startswith("expected saving (") and s.endswith(f"after {n})") for s in labels)
    # the first drawn attempt and the last are labelled ticks; the prior is stated
    first = int(np.flatnonzero(np.isfinite(top.lines[0].get_ydata()))[0]) + 1
    ticks = [int(t) for t in bottom.get_xticks()]
    assert ticks[0] == first and ticks[-1] == n
    assert fig.get_supxlabel().startswith("prior: uniform Dirichlet (1 per outcome)")
    assert f"drawn from attempt {first}," in fig.get_supxlabel()
