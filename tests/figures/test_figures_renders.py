"""Fig. 1 from the simulator: said to be a rendering, success and failure told apart by
numbers from the simulator (height above the seat, offset), no shadow stripes."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from matplotlib.figure import Figure

from preempt.figures import sequence
from preempt.figures.style import DOUBLE_COLUMN_IN, Style
from preempt.sim.render import RenderUnavailableError
from preempt.sim.robot import SimRobot

PROJECT_ROOT = Path(__file__).resolve().parents[2]


def _params() -> dict[str, Any]:
    return yaml.safe_load((PROJECT_ROOT / "params.yaml").read_text())


def _shot(height_mm: float, offset_px: float, seated: bool) -> sequence.Snapshot:
    rng = np.random.default_rng(0)
    return sequence.Snapshot(
        close=rng.random((48, 64, 3)),
        top=rng.random((36, 36, 3)),
        height_mm=height_mm,
        seated=seated,
        offset_mm=offset_px / 10,
        hole_px=np.array([[18.0 + offset_px, 18.0], [30.0 + offset_px, 18.0]]),
        bearing_px=np.array([[18.0, 18.0], [29.0, 18.0]]),
        twist_px=np.column_stack([np.linspace(10, 50, 8), np.full(8, 30.0)]),
    )


def test_layout_says_rendering_and_tells_success_from_failure(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    drawn: list[Figure] = []
    monkeypatch.setattr(sequence, "save_figure", lambda fig, out, style: drawn.append(fig) or {})
    shots = {state: _shot(8.0, 3.0, False) for _, state, _ in sequence.PANELS}
    shots["seated"] = _shot(0.0, 0.0, True)
    texts = sequence.captions(sequence.sim_config(_params()))
    assert "0.8 mm" in texts[2] and "3 mm" in texts[5] and "6 twists" in texts[5]
    sequence.layout(shots, texts, 15.0, tmp_path / "f", Style())
    fig = drawn[0]
    assert fig.get_size_inches()[0] == pytest.approx(DOUBLE_COLUMN_IN)
    assert "simulation renderings (not photographs)" in fig.get_suptitle()
    tops = [ax for sub in fig.subfigs for ax in sub.axes if "from above" in ax.get_title("left")]
    letters = [ax.texts[0].get_text() for ax in tops]
    assert letters == ["C′", "D′", "E′", "F′"]  # a lettered top view per state from contact on
    titles = [ax.get_title(loc="left") for ax in tops]
    assert "bearing seated" in titles[2] and "8.0 mm above its seat" in titles[3]
    assert "(3.0 at contact)" in titles[3] and "at contact" not in titles[2]  # F's offset
    texts_d = [t.get_text() for t in fig.subfigs[0].axes[3].texts]
    assert "D" in texts_d and "twist ±15°" in texts_d


def test_the_scene_casts_no_shadows() -> None:
    """At the source: every renderer of the cell (figures, `preempt.sim.render`) is shadow-free."""
    robot = SimRobot(sequence.sim_config(_params()), seed=0)
    assert robot.model.nlight >= 1
    assert not robot.model.light_castshadow.any()


def test_capture_reads_success_and_failure_from_the_simulator() -> None:
    try:
        shots = sequence.capture(_params())
    except RenderUnavailableError as err:
        pytest.skip(f"no offscreen OpenGL context (MUJOCO_GL=egl or osmesa) here: {err}")
    assert set(shots) == {state for _, state, _ in sequence.PANELS}
    assert shots["seated"].seated and shots["seated"].height_mm < 1.0
    assert not shots["failed"].seated and shots["failed"].height_mm > 5.0  # on the plate
    assert shots["failed"].offset_mm == pytest.approx(3.0, abs=0.5)
    assert shots["contact"].offset_mm == pytest.approx(0.8, abs=0.2)
    # the projected rims: the hole's radius exceeds the bearing's by the clearance
    hole, bearing = shots["seated"].hole_px, shots["seated"].bearing_px
    assert np.hypot(*(hole[1] - hole[0])) >= np.hypot(*(bearing[1] - bearing[0]))
    assert not np.array_equal(shots["seated"].close, shots["approach"].close)
