"""The shared uncertainty rule and the plain-word names, and the figures that use them."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from matplotlib.figure import Figure

from preempt import vocabulary
from preempt.figures import sim_closed_loop
from preempt.figures.style import Style
from preempt.figures.uncertainty import Bootstrap, mean_interval, seed_marker, wilson

BOOT = Bootstrap(replicates=2000, confidence=0.95, seed=0)


def test_the_episode_bootstrap_interval_holds_the_mean_and_narrows_with_n() -> None:
    rng = np.random.default_rng(1)
    few, many = rng.exponential(60.0, 30), rng.exponential(60.0, 600)
    lo, hi = mean_interval(few, BOOT)
    assert lo < few.mean() < hi
    lo2, hi2 = mean_interval(many, BOOT)
    assert hi2 - lo2 < (hi - lo) / 2  # 20 times the episodes: about a quarter the width
    assert mean_interval(few, BOOT) == (lo, hi)  # seeded: the same replicates every time


def test_wilson_matches_the_textbook_value() -> None:
    lo, hi = wilson(8, 10)  # Wilson (1927): 8 of 10 -> 0.490 to 0.943
    assert lo == pytest.approx(0.4902, abs=1e-3) and hi == pytest.approx(0.9433, abs=1e-3)
    assert np.isnan(wilson(0, 0)[0])
    assert seed_marker(0) != seed_marker(1) != seed_marker(2)


def test_plain_names_for_every_config_name() -> None:
    assert vocabulary.model_name("paper_fcn") == "paper's FCN"
    assert vocabulary.model_name("gru@ensemble") == "GRU, fold ensemble"
    assert vocabulary.model_name("new_model") == "new model"  # unknown: still no underscore
    assert vocabulary.arm_name("khanna_stream") == "Khanna & Narayan FCN, stream segments"
    assert vocabulary.calibrator_name("identity") == "raw"
    assert vocabulary.rule_name(0.9, 0, 0.02) == "θ 0.90 from contact"
    assert vocabulary.rule_name(0.79, 300, 0.02) == "θ 0.79, 6.0 s after contact"
    timed = {"kind": "timed_threshold"}
    assert vocabulary.policy_name(timed) == "time-varying threshold θ(t)"
    raw = {"kind": "stopping", "policy": {"horizon": "end", "commit_threshold": 0.9}}
    assert vocabulary.policy_name(raw) == "end-of-attempt stopping, commits at P(success) ≥ 0.90"
    cal = {"horizon": "any", "calibrator": {"method": "platt"}, "commit_threshold": 0.4,
           "commit_threshold_raw": 0.9}  # fmt: skip
    assert vocabulary.policy_name({"kind": "stopping", "policy": cal}) == (
        "optimal stopping, Platt-calibrated, commits at P(success) ≥ 0.90"
    )
    assert vocabulary.decision_period_name(25, 0.02) == "decides every 0.5 s"
    assert vocabulary.decision_period_name(1, 0.02) == "decides every sample"


def _closed_loop() -> tuple[pd.DataFrame, pd.DataFrame]:
    episodes = pd.DataFrame(
        {
            "policy": ["reactive"] * 4 + ["preemptive"] * 4,
            "attempts": [1, 2, 3, 1, 1, 2, 2, 1],
            "makespan_s": [20.0, 90.0, 160.0, 25.0, 21.0, 50.0, 60.0, 24.0],
        }
    )
    attempts = pd.DataFrame(
        {"policy": ["reactive"] * 4, "label": [0, 1, 0, 1], "peak_p_failure": [0.95, 0.1, 0.9, 0.2]}
    )
    return episodes, attempts


def test_sim_closed_loop_merges_equal_predictions_and_draws_each_mean_s_interval(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    equal = {"eq9_derived_step1_s": 80.0, "eq1": {"derived_step1_s": 57.4, "eq1_printed_s": 57.4}}
    merged = sim_closed_loop.predictions({"predictions": equal})["preemptive"]
    assert len(merged) == 1 and "derived = printed" in merged[0][0]
    apart = {"eq1": {"derived_step1_s": 60.0, "eq1_printed_s": 55.0}}
    assert len(sim_closed_loop.predictions({"predictions": apart})["preemptive"]) == 2
    drawn: list[Figure] = []
    monkeypatch.setattr(
        sim_closed_loop, "save_figure", lambda fig, out, style: drawn.append(fig) or {}
    )
    episodes, attempts = _closed_loop()
    sim_closed_loop.make(
        episodes, {"predictions": equal}, tmp_path / "f", Style(), attempts, 0.9, BOOT
    )
    ax, bx, cx, _ = drawn[0].axes
    assert ax.get_ylabel() == "episodes per 20 s bin"  # the bin width is said
    assert not bx.lines[2:]  # the CDFs carry no unexplained vertical lines
    texts = [t.get_text() for t in cx.texts]
    reactive = mean_interval(episodes["makespan_s"].to_numpy()[:4], BOOT)
    assert f"  73.8 s ({reactive[0]:.1f}–{reactive[1]:.1f})" in texts
    assert [t.get_text() for t in cx.get_yticklabels()][-1].startswith("Eq. 1 derived = printed")


def _ablation() -> tuple[dict, dict]:
    arms = ("paper_stream", "paper_windows")
    auc = {("paper_stream", 0): 0.97, ("paper_stream", 1): 1.0, ("paper_windows", 0): 0.9,
           ("paper_windows", 1): 0.95}  # fmt: skip
    jobs = [{"config": a, "seed": s, "val_window_auc": auc[a, s]} for a in arms for s in (0, 1)]
    configs = [
        {"config": a, "val_window_auc_mean": np.mean([auc[a, 0], auc[a, 1]]),
         "val_window_auc_sd": 0.05}
        for a in arms
    ]  # fmt: skip
    diffs = [auc["paper_windows", s] - auc["paper_stream", s] for s in (0, 1)]
    comparison = {
        "comparisons": [
            {"id": "sampling", "baseline": "paper_stream", "alternative": "paper_windows",
             "metrics": {"val_window_auc": {"seeds": [0, 1], "diff_per_seed": diffs,
                                            "diff_mean": float(np.mean(diffs)),
                                            "paired_t_p": 0.5}}}
        ]
    }  # fmt: skip
    return {"configurations": configs, "jobs": jobs}, comparison


def test_ablation_tells_seeds_apart_stays_under_auc_one_and_draws_the_differences(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from preempt.figures import ablation

    drawn: list[Figure] = []
    monkeypatch.setattr(ablation, "save_figure", lambda fig, out, style: drawn.append(fig) or {})
    summary, comparison = _ablation()
    ablation.make(summary, tmp_path / "a", Style(), comparison)
    values, differences = (ax for ax in drawn[0].axes if ax.get_visible())
    assert values.get_xlim()[1] <= 1.0  # no whisker, no axis past AUC 1
    markers = {line.get_marker() for line in values.lines if line.get_marker() != "|"}
    assert markers == {seed_marker(0), seed_marker(1)}
    seeds_x = sorted(x for line in differences.lines for x in line.get_xdata()[:1])
    assert seeds_x[0] == pytest.approx(-0.07) and "(p 0.50)" in differences.texts[0].get_text()
    labels = [t.get_text() for t in differences.get_yticklabels()]
    assert labels == ["random windows − stream segments\n(paper's FCN)"]


def test_fig5abc_decision_star_leaves_the_output_visible_and_says_what_it_decided() -> None:
    from preempt.figures import detector_traces

    style = Style()
    _, (ax, bx) = style.figure(ncols=2)
    detector_traces._decision(ax, 16.9, np.array([0.03, 0.97]), 1, 17.0, style)
    star = ax.lines[0]
    assert star.get_marker() == "*" and star.get_markerfacecolor() == "none"  # hollow
    assert ax.texts[0].get_text().startswith("Neg at 16.9 s, P = 0.97\n(its only output")
    assert ax.texts[0].get_horizontalalignment() == "right"  # late: words to its left
    detector_traces._decision(bx, 16.9, np.array([0.99, 0.01]), 40, 70.0, style)
    assert bx.texts[0].get_text() == "Pos at 16.9 s, P = 0.99"
    assert bx.texts[0].get_horizontalalignment() == "left"  # early: words to its right


def test_fig6_points_sit_at_the_experiment_and_a_cramped_note_names_its_side() -> None:
    from preempt.figures import sweep

    style = Style()
    _, (ax, bx) = style.figure(ncols=2)
    x = np.linspace(10.0, 95.0, 18)
    d = pd.DataFrame(
        {"value": x, "is_experimental": np.isclose(x, x[4]), "reactive_s": 100.0,
         "preemptive_s": 80.0, "regime": np.where(x < 20.0, "mtn_ge_mts", "valid")}
    )  # fmt: skip
    meas = {p: sweep.Measured(m, (m - 15.0, m + 18.0), 120) for p, m in
            (("reactive", 101.6), ("preemptive", 83.4))}  # fmt: skip
    sweep._points(ax, d, meas, style)
    xs = sorted({round(float(v), 6) for line in ax.lines for v in line.get_xdata()})
    dodge = 0.012 * 85.0
    assert xs == pytest.approx([x[4] - dodge, x[4], x[4] + dodge])  # about 1 s either side
    sweep._switches(bx, d, style)
    note = bx.texts[0]
    assert note.get_text().startswith(" left of the dotted line:")  # too little room left
    assert note.get_horizontalalignment() == "left"


def test_fig2d_bars_stay_inside_bimodal_data_and_dots_print() -> None:
    from preempt.figures import timing_confusion

    style = Style()
    _, ax = style.figure()
    bimodal = np.r_[np.full(30, 38.0), np.full(28, 70.0)]  # the preemptive MTF's shape
    samples = {t: np.array([]) for t in timing_confusion.TIMES}
    samples["mtf_s"] = bimodal
    timing_confusion._times(ax, "held_out", samples, style)
    bar = next(line for line in ax.lines if len(line.get_xdata()) == 2)
    lo, hi = bar.get_xdata()
    assert bimodal.min() <= lo <= hi <= bimodal.max()  # mean ± SD would reach 86 s
    assert ax.collections[0].get_sizes()[0] >= 6  # dots large enough to print


def test_trajectory_shares_name_every_segment_and_sets_in_words() -> None:
    from preempt.figures import trajectories

    style = Style()
    _, ax = style.figure()
    kinds = ["immediate"] * 60 + ["monotone"] * 37 + ["fluctuating"] * 3
    attempts = [trajectories.Attempt.__new__(trajectories.Attempt) for _ in kinds]
    for a, kind in zip(attempts, kinds, strict=True):
        object.__setattr__(a, "kind", kind)
    trajectories._shares(ax, {"recorded": attempts}, {"recorded": "recorded"})
    texts = [t.get_text() for t in ax.texts]
    assert "3 (3%)" in texts  # a narrow segment's count stands under it
    assert not [v for v in trajectories.SHORT.values() if v.endswith((", R", ", P"))]


class _FakeRenderer:
    """What `on_white` uses of a mujoco.Renderer: an RGB render, then a segmentation one."""

    def __init__(self) -> None:
        self.segmenting = False

    def render(self) -> np.ndarray:
        if self.segmenting:
            seg = np.zeros((2, 2, 2), dtype=np.int32)
            seg[0, 0, 0] = -1  # no geom behind this pixel: the sky
            return seg
        return np.full((2, 2, 3), 40, dtype=np.uint8)

    def enable_segmentation_rendering(self) -> None:
        self.segmenting = True

    def disable_segmentation_rendering(self) -> None:
        self.segmenting = False


def test_the_sky_is_painted_white_and_the_parts_kept() -> None:
    from preempt.figures.sim_view import PAPER_WHITE, on_white

    renderer = _FakeRenderer()
    image = on_white(renderer)  # type: ignore[arg-type]
    assert tuple(image[0, 0]) == PAPER_WHITE and tuple(image[1, 1]) == (40, 40, 40)
    assert not renderer.segmenting  # left as it was found
