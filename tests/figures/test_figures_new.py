"""The figures added for issue 6: Fig. 1 and 4A (simulator renders), Fig. 5A-C from our
detector, training curves. Synthetic inputs; each figure is drawn twice and must be a
real picture, byte-identical both times. Renders are skipped (with the reason) where no
offscreen OpenGL context can be made."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np
import pandas as pd
import pytest
import yaml

from preempt.data.store import Store
from preempt.figures import our_traces, sequence, setup, training_curves
from preempt.figures.style import FigureInputError, Style
from preempt.sim.render import RenderUnavailableError

PROJECT_ROOT = Path(__file__).resolve().parents[2]


def _params() -> dict[str, Any]:
    return yaml.safe_load((PROJECT_ROOT / "params.yaml").read_text())


def _same_twice(make: Callable[[Path], dict[str, Path]], tmp_path: Path) -> Path:
    a, b = make(tmp_path / "a"), make(tmp_path / "b")
    for fmt, path in a.items():
        assert path.read_bytes() == b[fmt].read_bytes(), fmt
    return a["png"]


def _skip_without_gl(err: Exception) -> None:
    pytest.skip(f"no offscreen OpenGL context (MUJOCO_GL=egl or osmesa) here: {err}")


# --- Fig. 1 -----------------------------------------------------------------------------


# Fig. 1's tests: tests/figures/test_figures_renders.py


# --- Fig. 4A ----------------------------------------------------------------------------


def _camera(pos: tuple[float, ...], forward: tuple[float, ...]) -> SimpleNamespace:
    return SimpleNamespace(
        pos=pos,
        forward=forward,
        up=(0.0, 0.0, 1.0),
        frustum_near=1.0,
        frustum_top=0.5,
        frustum_bottom=-0.5,
        frustum_center=0.0,
    )


def test_project_pinhole_geometry() -> None:
    eyes = [_camera((-0.1, -5.0, 0.0), (0, 1, 0)), _camera((0.1, -5.0, 0.0), (0, 1, 0))]
    px = setup.project(np.array([[0, 0, 0], [1, 0, 0], [0, 0, 1], [2, 5, 0]]), eyes, 200, 100)
    # the eyes' mean looks at the origin: image centre; +x right, +z up, farther is smaller
    np.testing.assert_allclose(px[0], [100, 50])
    np.testing.assert_allclose(px[1], [100 + 1 / 5 * 100, 50])
    np.testing.assert_allclose(px[2], [100, 50 - 1 / 5 * 100])
    np.testing.assert_allclose(px[3], [100 + 2 / 10 * 100, 50])
    with pytest.raises(ValueError, match="behind"):
        setup.project(np.array([[0, -10, 0]]), eyes, 200, 100)


def test_setup_render_labels_the_parts(
    tmp_path: Path, style: Style, readable_png: Callable[[Path], None]
) -> None:
    try:
        image, pixels = setup.render_setup(_params())
    except RenderUnavailableError as err:
        _skip_without_gl(err)
    h, w = image.shape[:2]
    for key in ("ft", "ft_x", "ft_y", "ft_z", "bearing", "finger", "hole", "plate"):
        col, row = pixels[key]
        assert 0 <= col < w and 0 <= row < h, key
    # the F/T frame's z axis points down the tool: its tip is lower in the image
    assert pixels["ft_z"][1] > pixels["ft"][1] + 20
    # the sensor sits above the bearing, the bearing above the plate
    assert pixels["ft"][1] < pixels["bearing"][1] < pixels["plate"][1]
    cfg = sequence.sim_config(_params())

    def make(out: Path) -> dict[str, Path]:
        from preempt.figures.style import save_figure

        return save_figure(setup.annotate(image, pixels, cfg, style), out, style)

    readable_png(_same_twice(make, tmp_path))


# --- Fig. 5A-C from our detector -----------------------------------------------------


def _decisions(store: Store, scorer: Any, rule: Any) -> pd.DataFrame:
    from preempt.detect.offline import decide

    table = decide(store, store.ids("reactive"), scorer, rule)
    return table.assign(source="ours", set="reactive")


def test_pick_takes_the_median_decision_time_or_duration_of_the_cell() -> None:
    table = pd.DataFrame(
        {
            "attempt_id": [10, 11, 12, 13, 14, 15, 16],
            "success": [False, False, False, False, True, False, True],
            "code": [-1, -1, -1, -1, 0, 0, 1],
            "duration_s": [50.0, 10.0, 30.0, 30.0, 20.0, 40.0, 5.0],
            "decision_time_s": [14.0, 9.0, 30.0, 20.0, np.nan, np.nan, 3.0],
            "decision_index": [1, 1, 1, 1, -1, -1, 1],
            "source": "ours",
            "set": "reactive",
        }
    )
    # TN by decision time: 11 (9 s), 10 (14), 13 (20), 12 (30): lower median = 10
    row = our_traces.pick(table, "fig5b_true_negative")
    assert row["attempt_id"] == 10 and row["rule"] == "median decision time of the 4 TN"
    # unclassified (no decision) by duration, NCS and NCF pooled: 14 (20 s), 15 (40 s) -> 14
    row = our_traces.pick(table, "fig5a_unclassified")
    assert row["attempt_id"] == 14 and row["cell"] == "ncs"
    # no FP: the median-duration failure instead (11, 12, 13, 15, 10: 13), titled so
    row = our_traces.pick(table, "fig5c_false_positive")
    assert row["attempt_id"] == 13 and row["cell"] == "tn"
    assert row["rule"] == "median duration of the 5 TN/FP/NCF"
    with pytest.raises(FigureInputError, match="no reactive attempt"):
        our_traces.pick(table[table["success"]], "fig5b_true_negative")
    with pytest.raises(FigureInputError, match="source='ours'"):
        our_traces.pick(table.assign(source="authors"), "fig5b_true_negative")


@pytest.mark.parametrize(
    ("seed", "scale", "names"),
    [
        (2, 10.0, ("fig5b_true_negative", "fig5c_false_positive")),  # no FP: fallback
        (3, 3.0, ("fig5a_unclassified", "fig5c_false_positive")),
    ],
)
def test_our_traces_png_and_decision_check(
    synthetic_store: Store,
    tmp_path: Path,
    style: Style,
    readable_png: Callable[[Path], None],
    seed: int,
    scale: float,
    names: tuple[str, ...],
) -> None:
    from preempt.detect.rule import DecisionRule
    from preempt.detect.scorer import untrained_scorer

    scorer = untrained_scorer(_params()["model"]["net"], seed=seed, logit_scale=scale)
    rule = DecisionRule(threshold=0.9, window=scorer.window)
    table = _decisions(synthetic_store, scorer, rule)
    for name in names:
        row = our_traces.pick(table, name)
        tr = our_traces.trace(synthetic_store, row, scorer, rule)
        assert tr.cell in our_traces.FALLBACK[name]  # the cell, or its true-label group
        # prediction starts at the first full window after contact
        contact = int(synthetic_store.attempts.loc[tr.attempt_id, "contact_index"])
        assert tr.first_window_end_s == pytest.approx((contact + rule.window - 1) * 0.02)
        assert tr.probs.shape == (tr.prob_time_s.size, 2)
        assert (np.isnan(tr.decision_time_s)) == (tr.decision == "")
        png = _same_twice(
            lambda out, name=name, tr=tr: our_traces.make(name, tr, 0.9, out, style),
            tmp_path / name,
        )
        readable_png(png)
        stale = row.copy()
        stale["decision_index"] = int(row["decision_index"]) + 7
        with pytest.raises(FigureInputError, match="stale"):
            our_traces.trace(synthetic_store, stale, scorer, rule)


# --- training curves ------------------------------------------------------------------


def _live(tmp: Path, epochs: int = 5, steps: int = 10) -> Path:
    """A DVCLive plots/metrics tree like the train stage's, with the post-fit row."""
    base = tmp / "plots" / "metrics"
    rng = np.random.default_rng(1)
    ends = np.arange(1, epochs + 1) * steps - 1
    (base / "train").mkdir(parents=True)
    (base / "val").mkdir()

    def write(key: str, steps_: np.ndarray, values: np.ndarray) -> None:
        pd.DataFrame({"step": steps_, key.split("/")[-1]: values}).to_csv(
            base / f"{key}.tsv", sep="\t", index=False
        )

    log_steps = np.arange(4, epochs * steps, 5)
    epoch_steps = np.sort(np.concatenate([log_steps, ends, [epochs * steps]]))
    epoch_of = np.minimum(epoch_steps // steps, epochs)
    write("epoch", epoch_steps, epoch_of)
    loss = np.linspace(0.7, 0.3, epochs)
    write("train/window_ce", ends, loss)
    val = np.concatenate([loss + 0.05 + 0.02 * rng.random(epochs), [0.11]])  # + post-fit row
    write("val/loss", np.append(ends, epochs * steps), val)
    write("val/window_auc", np.append(ends, epochs * steps), np.linspace(0.6, 0.9, epochs + 1))
    write("val/attempt_auc", np.append(ends, epochs * steps), np.linspace(0.7, 0.95, epochs + 1))
    return base


def test_training_curves_per_epoch_and_png(
    tmp_path: Path, style: Style, readable_png: Callable[[Path], None]
) -> None:
    base = _live(tmp_path)
    curves = training_curves.per_epoch(base, epochs=5)
    assert curves["epoch"].tolist() == [1, 2, 3, 4, 5]
    np.testing.assert_allclose(curves["train/window_ce"], np.linspace(0.7, 0.3, 5))
    assert 0.11 not in curves["val/loss"].tolist()  # the post-fit validation is left out
    np.testing.assert_allclose(curves["val/window_auc"], np.linspace(0.6, 0.9, 6)[:5])
    png = _same_twice(lambda out: training_curves.make(curves, 4, "val/loss", out, style), tmp_path)
    readable_png(png)
    (base / "val" / "loss.tsv").unlink()
    with pytest.raises(FigureInputError, match="dvc repro train"):
        training_curves.per_epoch(base, epochs=5)


def test_training_curves_cli(
    tmp_path: Path, readable_png: Callable[[Path], None], caplog: pytest.LogCaptureFixture
) -> None:
    import json

    from preempt.cli import main

    base = _live(tmp_path)
    summary = tmp_path / "train.json"
    summary.write_text(json.dumps({"epochs": 5, "best_epoch": 3}))
    out = tmp_path / "fig"
    args = ["figure", "fig_training_curves", "--out", str(out)]
    args += ["--params", str(PROJECT_ROOT / "params.yaml"), "--input", f"plots={base}"]
    assert main([*args, "--input", f"train={summary}"]) == 0
    readable_png(tmp_path / "fig.png")
    assert main(args) == 2
    assert caplog.messages[-1].endswith("needs --input train=metrics/train.json")
