"""Figures from data: histogram, timeline, sweep, behaviour tree; style; CLI."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pytest
import yaml

from preempt.figures import behavior_tree, sweep
from preempt.figures.episodes import Conventions
from preempt.figures.style import FigureInputError, Style
from preempt.paths import PROJECT_ROOT

CONV = Conventions(time_source="samples", sample_period_s=0.02, sd_ddof=0)


# histogram, timeline: tests/figures/test_figures_exemplars.py (issue 15)


def _sweep_table() -> pd.DataFrame:
    rows = []
    for name in ("p_fail", "mtn_s"):
        x = np.linspace(0.0, 1.0, 11) if name == "p_fail" else np.linspace(10, 60, 11)
        react = 30 + 50 * x if name == "p_fail" else np.full(11, 80.0)
        pre = react - (10 - 0.3 * x if name == "mtn_s" else 5.0)
        for i, v in enumerate(x):
            rows.append(
                {
                    "parameter": name,
                    "value": v,
                    "is_experimental": i == 5,
                    "regime": "mtn_ge_mts" if name == "mtn_s" and v > 40 else "valid",
                    "reactive_s": react[i],
                    "preemptive_s": pre[i],
                    "saved_s": react[i] - pre[i],
                    "preemption_helps": pre[i] < react[i],
                    "predictor_is_placeholder": True,
                }
            )
    return pd.DataFrame(rows)


STATS = {
    "reactive": {"makespan_mean_s": 101.6, "makespan_mean_ci_s": [83.3, 121.5], "episodes": 120},
    "preemptive": {"makespan_mean_s": 83.4, "makespan_mean_ci_s": [71.3, 96.1], "episodes": 120},
}
MEASURED = sweep.measured(STATS, "stats.json")


def test_sweep_png_and_shaded_runs(
    tmp_path: Path, style: Style, readable_png: Callable[[Path], None]
) -> None:
    from preempt.figures.print_size import measure_pdf

    style = Style(dpi=60, formats=("png", "pdf"))
    out = sweep.make(_sweep_table(), MEASURED, tmp_path / "s", style)
    readable_png(out["png"])
    size = measure_pdf(out["pdf"])  # at print size: double column, text >= 7 pt
    assert size.width_in <= 7.21 and size.min_font_pt >= 7.0
    assert sweep._runs(np.array([True, True, False, True])) == [(0, 1), (3, 3)]
    assert sweep._runs(np.array([False, False])) == []


def test_sweep_missing_column_is_named(tmp_path: Path) -> None:
    path = tmp_path / "bad.csv"
    _sweep_table().drop(columns="preemption_helps").to_csv(path, index=False)
    with pytest.raises(FigureInputError, match=r"bad\.csv.*preemption_helps"):
        sweep.read_sweep(path)
    with pytest.raises(FigureInputError, match=r"stats\.json.*experiment_stats"):
        sweep.measured({"reactive": STATS["reactive"]}, "stats.json")


def test_behavior_tree_png(
    tmp_path: Path, style: Style, readable_png: Callable[[Path], None]
) -> None:
    out = behavior_tree.make(tmp_path / "bt", style)
    assert "Loop (N=6)" in out["dot"].read_text()
    readable_png(out["png"])


def test_style_from_params_and_errors() -> None:
    params = yaml.safe_load((PROJECT_ROOT / "params.yaml").read_text())
    style = Style.from_params(params)
    assert style.policy("reactive") != style.policy("preemptive")
    assert len(set(style.palette.values())) == len(style.palette)  # one colour per policy
    with pytest.raises(FigureInputError, match="formats"):
        Style(formats=("png", "gif"))
    with pytest.raises(FigureInputError, match="figures"):
        Style.from_params({})


def test_cli_writes_every_format(tmp_path: Path, readable_png: Callable[[Path], None]) -> None:
    from preempt.cli import main

    csv = tmp_path / "sweep.csv"
    _sweep_table().to_csv(csv, index=False)
    stats = tmp_path / "stats.json"
    stats.write_text(json.dumps(STATS))
    assert (
        main(
            [
                "figure",
                "fig6_sweep",
                "--out",
                str(tmp_path / "f"),
                "--input",
                f"sweep={csv}",
                "--input",
                f"stats={stats}",
                "--params",
                str(PROJECT_ROOT / "params.yaml"),
            ]
        )
        == 0
    )
    readable_png(tmp_path / "f.png")
    assert (tmp_path / "f.pdf").read_bytes().startswith(b"%PDF")


def test_network_layers_from_a_forward_pass(
    tmp_path: Path, style: Style, readable_png: Callable[[Path], None]
) -> None:
    from preempt.figures import network

    params = yaml.safe_load((PROJECT_ROOT / "params.yaml").read_text())
    model = network.build_model(params["model"])
    layers = network.trace_layers(model)
    kinds = [layer.kind for layer in layers]
    assert kinds == [
        "Input",
        "Conv1D",
        "Conv1D",
        "MaxPool1D",
        "Flatten",
        "Dense",
        "Dropout",
        "Dense",
    ]
    # valid dilated convolutions shorten the window by (k - 1) * d each; pool floors
    length = model.window
    for layer, conv in zip(layers[1:3], model.convs, strict=True):
        length -= (conv.kernel_size[0] - 1) * conv.dilation[0]
        assert layer.shape == (conv.out_channels, length)
    assert layers[3].shape == (model.convs[-1].out_channels, length // model.pool)
    assert layers[4].shape == (layers[3].shape[0] * layers[3].shape[1],)
    assert layers[-1].shape == (2,)
    assert sum(layer.params for layer in layers) == sum(p.numel() for p in model.parameters())
    assert "ReLU" in layers[1].detail and "ReLU" not in layers[-1].detail
    out = network.make(params["model"], tmp_path / "net", style)
    readable_png(out["png"])


def test_network_refuses_other_models() -> None:
    from preempt.figures import network

    with pytest.raises(FigureInputError, match="DilatedFCN"):
        network.build_model({"net": {"_target_": "preempt.models.recurrent.GRUClassifier"}})


def test_figures_are_reproducible_byte_for_byte(tmp_path: Path) -> None:
    style = Style(dpi=50, formats=("png", "pdf"))
    a = behavior_tree.make(tmp_path / "a", style)
    b = behavior_tree.make(tmp_path / "b", style)
    c = sweep.make(_sweep_table(), MEASURED, tmp_path / "c", style)
    d = sweep.make(_sweep_table(), MEASURED, tmp_path / "d", style)
    for x, y in ((a, b), (c, d)):
        for fmt in ("png", "pdf"):
            assert x[fmt].read_bytes() == y[fmt].read_bytes(), fmt


def _detect_json() -> dict:
    """A detect.json in the stage's format: held_out from a real `Confusion`."""
    from preempt.detect.confusion import Confusion

    success = np.array([True, True, True, False, False, False, False])
    code = np.array([1, -1, 0, -1, -1, 1, 0])  # Pos, Neg, none as the detect stage codes them
    t = np.where(code == 0, np.nan, 10.0 + np.arange(7))
    conf = Confusion.from_decisions(success, code, t, 20.0 + np.arange(7.0))
    return {
        "held_out": {"experiment": "reactive", **conf.as_dict()},
        "authors_detector": {
            "label_x_decision": {
                "success_pos": 4,
                "success_neg": 0,
                "success_none": 5,
                "failure_pos": 3,
                "failure_neg": 9,
                "failure_none": 1,
            },
            "mtn_s": 19.5,
            "mtp_s": 22.1,
        },
    }


def test_timing_confusion_png(
    tmp_path: Path, style: Style, readable_png: Callable[[Path], None]
) -> None:
    from preempt.figures import timing_confusion as tc

    detect = _detect_json()
    sets = tc.confusion_sets(detect)
    assert sum(sets["held_out"]["counts"].values()) == 7
    assert sets["authors_detector"]["counts"]["tn"] == 9  # the png: test_figures_exemplars
    only_authors = {"authors_detector": detect["authors_detector"]}
    assert list(tc.confusion_sets(only_authors)) == ["authors_detector"]
    with pytest.raises(FigureInputError, match="neither"):
        tc.confusion_sets({})


def test_detector_outcome_names() -> None:
    from preempt.figures.detector_traces import outcomes

    table = pd.DataFrame(
        {
            "success": [True, True, True, False, False, False],
            "detector_decision": ["success", "failure", "none", "failure", "success", "none"],
        }
    )
    assert list(outcomes(table)) == ["TP", "FN", "NCS", "TN", "FP", "NCF"]


def test_detector_traces_png(
    synthetic_store: Any, tmp_path: Path, style: Style, readable_png: Callable[[Path], None]
) -> None:
    from dataclasses import replace

    from preempt.figures import detector_traces

    attempts = synthetic_store.attempts.copy()
    pre = attempts.index[attempts["experiment"] == "preemptive"]
    # the generator decides every one: no unclassified attempt, and that column says so
    assert detector_traces.pick(attempts)["A: unclassified"] is None
    readable_png(detector_traces.make(synthetic_store, tmp_path / "gap", style, 0.9)["png"])
    # relabel two attempts' first decisions so that every panel has an attempt to show
    ok = [i for i in pre if attempts.at[i, "success"]]
    bad = [i for i in pre if not attempts.at[i, "success"]]
    attempts.loc[ok[0], "detector_decision"] = "none"
    attempts.loc[bad[0], "detector_decision"] = "success"
    store = replace(synthetic_store, attempts=attempts)
    chosen = detector_traces.pick(store.attempts)
    assert chosen["A: unclassified"] == ok[0] and chosen["C: false positive"] == bad[0]
    readable_png(detector_traces.make(store, tmp_path / "d", style, 0.9)["png"])


def _decisions_csv(tmp_path: Path) -> Path:
    """A decisions table in the detect stage's CSV format (+ rows of another source)."""
    rng = np.random.default_rng(0)
    n = 40
    success = rng.random(n) < 0.5
    code = np.where(
        success,
        rng.choice([1, -1, 0], n, p=[0.6, 0.1, 0.3]),
        rng.choice([-1, 1, 0], n, p=[0.6, 0.1, 0.3]),
    )
    duration = np.where(success, 30.0, 70.0) + rng.random(n)
    frame = pd.DataFrame(
        {
            "attempt_id": np.arange(n)[::-1],
            "success": success,
            "n_samples": 1000,
            "duration_s": duration,
            "decision": "",
            "code": code,
            "decision_time_s": np.where(code != 0, 0.4 * duration, np.nan),
            "source": "ours",
            "set": "reactive",
            "in_sample": False,
        }
    )
    other = frame.assign(source="authors", set="preemptive")
    path = tmp_path / "decisions.csv"
    pd.concat([frame, other]).to_csv(path, index=False)
    return path


def test_adoption_outcomes_and_png(
    tmp_path: Path, style: Style, readable_png: Callable[[Path], None]
) -> None:
    from preempt.figures import adoption

    table = pd.read_csv(_decisions_csv(tmp_path))
    outcomes, durations, negative = adoption.outcome_sequence(table)
    ours = table[table["source"] == "ours"].sort_values("attempt_id")
    assert len(outcomes) == len(ours) == 40
    assert durations == pytest.approx(ours["duration_s"].to_numpy())  # time order by id
    neg = np.array([o in ("tn", "fn") for o in outcomes])
    assert np.isfinite(negative[neg]).all() and np.isnan(negative[~neg]).all()
    succ = ours["success"].to_numpy(bool)
    assert all((o in ("tp", "fn", "ncs")) == s for o, s in zip(outcomes, succ, strict=True))
    readable_png(adoption.make(table, tmp_path / "a", style)["png"])
    with pytest.raises(FigureInputError, match="trained model"):
        adoption.outcome_sequence(table[table["source"] == "authors"])
