"""The downstream evaluation of a trained detector and the ablation stage, on tiny data."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from preempt import config
from preempt.analysis import downstream
from preempt.cli import main as cli_main
from preempt.data.store import Store
from preempt.report import ablation as report_ablation
from preempt.training.fit import code_fingerprint, fit

from .conftest import tiny_params


def test_downstream_is_the_detect_stage_eq1_on_the_validation_attempts(
    store: Store, tmp_path: Path
) -> None:
    import torch

    from preempt.detect.confusion import Confusion
    from preempt.detect.offline import decide
    from preempt.detect.rule import DecisionRule
    from preempt.makespan.measured import eq1_prediction

    params = tiny_params("khanna_fcn")
    _, lit = fit(params, store, tmp_path / "w", progress=False)
    with torch.no_grad():  # sharpen the briefly trained network so that the rule decides
        lit.model.out.weight.mul_(200.0)
        lit.model.out.bias.mul_(200.0)
    out = downstream.evaluate(params, store, lit, lit.val_attempt_ids)
    n_val = len(lit.val_attempt_ids)
    assert out["val_detect_attempts"] == n_val
    assert sum(out[f"val_detect_{c}"] for c in downstream.CELLS) == n_val
    assert out["test_experiment"] == "reactive"
    assert out["test_detect_attempts"] == len(store.ids("reactive"))
    # the same numbers as stage detect's own bookkeeping on the same attempts
    rule = DecisionRule.from_params(params["detect"], window=350)
    frame = decide(store, lit.val_attempt_ids, downstream.scorer_of(lit), rule)
    conf = Confusion.from_frame(frame)
    assert {c: out[f"val_detect_{c}"] for c in downstream.CELLS} == conf.counts
    eq1 = eq1_prediction(conf.eq1_args(mtn_if_no_neg_s=0.0))
    assert out["val_eq1_preemptive_s"] == pytest.approx(eq1["derived_step1_s"])
    assert conf.counts["tp"] + conf.counts["fn"] + conf.counts["tn"] + conf.counts["fp"] > 0
    off = downstream.evaluate(
        config.compose(
            [
                "model=khanna_fcn",
                "train=ci",
                "train.downstream.validation=false",
                "train.downstream.test=false",
            ]
        ),
        store,
        lit,
        lit.val_attempt_ids,
    )
    assert not any(k.startswith(("val_", "test_")) for k in off)


def test_makespans_follow_eq1_and_eq9_forms() -> None:
    from preempt.detect.confusion import Confusion

    # 2 TP, 1 FN, 2 TN, 1 NCF of 6 attempts: P_TP = 1/3, ...
    conf = Confusion(6, dict(tp=2, fn=1, tn=2, fp=0, ncs=0, ncf=1), 30.0, 60.0, 10.0, 20.0)
    m = downstream.makespans(conf)
    p_s = 3 / 6
    assert m["eq9_reactive_s"] == pytest.approx((1 + p_s * 30 + (1 - p_s) * 60) / p_s)
    # Eq. 1's chain: FN and TN cut at MTN and restart; only TP + NCS end the episode
    expected = (1 + 30 * 2 / 6 + 10 * 3 / 6 + 60 * 1 / 6) / (2 / 6)
    assert m["eq1_preemptive_s"] == pytest.approx(expected)
    assert m["eq1_saving_pct"] == pytest.approx(100 * (1 - expected / m["eq9_reactive_s"]))


def test_code_fingerprint_follows_the_model_module_only() -> None:
    fcn = code_fingerprint("preempt.models.fcn.DilatedFCN")
    assert fcn == code_fingerprint("preempt.models.fcn.DilatedFCN")
    assert fcn != code_fingerprint("preempt.models.recurrent.GRUClassifier")


@pytest.mark.slow  # over ~7 s: make test runs it, make check does not
def test_ablation_stage_tabulates_the_downstream_makespan(store_dir: Path, tmp_path: Path) -> None:
    """`preempt ablation` with `ablation=ci`: a real Hydra sweep (3 arms x 2 seeds, joblib
    launcher), its table with the downstream makespan, the comparison, the report's rows
    built from them, and the figure."""
    params = config.compose(["ablation=ci", "ablation.n_jobs=2", "ablation.threads=1"])
    params_file = tmp_path / "params.yaml"
    params_file.write_text(config.dump_params(params))
    out, runs = tmp_path / "metrics", tmp_path / "runs"
    rc = cli_main(
        [
            "ablation",
            "--store", str(store_dir),
            "--params", str(params_file),
            "--runs", str(runs),
            "--out", str(out),
        ]
    )  # fmt: skip
    assert rc == 0
    summary = json.loads((out / "summary.json").read_text())
    configs = {c["config"]: c for c in summary["configurations"]}
    assert set(configs) == {"paper_stream", "paper_windows", "khanna_stream"}
    assert len(summary["jobs"]) == 6
    for c in configs.values():
        assert c["seeds"] == 2
        assert c["val_eq1_preemptive_s_mean"] > 0 and c["val_eq9_reactive_s_mean"] > 0
        assert c["test_eq1_preemptive_s_mean"] > 0
    # the arms really differ in sampling: windows takes many more optimiser steps
    assert (
        configs["paper_windows"]["global_steps_mean"] > configs["paper_stream"]["global_steps_mean"]
    )
    assert "val_eq1_preemptive_s" in (out / "summary.md").read_text()
    comparison = json.loads((out / "comparison.json").read_text())
    sampling = next(c for c in comparison["comparisons"] if c["id"] == "sampling")
    assert sampling["metrics"]["val_eq1_preemptive_s"]["seeds"] == [0, 1]
    inputs = {"ablation_summary": summary, "ablation_comparison": comparison}
    rows = report_ablation.fragment(inputs, params).rows
    ids = {r.id for r in rows}
    assert {"ablation_sampling_makespan_diff_s", "ablation_sampling_attempt_auc_diff"} <= ids
    assert all(isinstance(r.reproduced, int | float) for r in rows)
    # the figure
    from preempt.figures import ablation as fig
    from preempt.figures.style import Style

    written = fig.draw(
        "fig_ablation", {"summary": out / "summary.json"}, tmp_path / "fig", Style(), params
    )
    pixels = np.asarray(Image.open(written["png"]).convert("L"), dtype=float)
    assert pixels.std() > 5.0 and (pixels < 128).mean() > 0.002
