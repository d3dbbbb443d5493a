"""Stage `detect` end to end: a tiny model exported as `preempt train` does, a synthetic store."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pytest
import torch
import yaml

from preempt.cli import main
from preempt.data.store import Store
from preempt.detect.confusion import Confusion
from preempt.detect.scorer import ModelFileError, load_scorer
from preempt.detect.stage import eq1_prediction
from preempt.makespan.formulas import eq1_printed
from preempt.makespan.params import PredictorRates
from preempt.results import Fragment

from .conftest import MEAN, STD, confident_scorer

#: a seed whose confident untrained network gives Pos, Neg and none on the synthetic
#: reactive attempts at threshold 0.6 (so every part of the stage has something to count)
SEED = 6


class _Lit:
    """What `preempt.training.fit.export` asks of a trained module: `detector()`."""

    def __init__(self, model: torch.nn.Module) -> None:
        self.model = model

    def detector(self) -> torch.nn.Module:
        from preempt.training.module import Detector

        return Detector(self.model, torch.from_numpy(MEAN), torch.from_numpy(STD)).eval()


@pytest.fixture(scope="module")
def exported(tmp_path_factory: pytest.TempPathFactory, params: dict[str, Any]) -> Path:
    from preempt.training.fit import export

    out = tmp_path_factory.mktemp("model")
    export(_Lit(confident_scorer(params["model"]["net"], SEED).model), params, out)
    return out


def test_load_scorer_reads_the_train_export(exported: Path, params: dict[str, Any]) -> None:
    scorer = load_scorer(exported / "model.pt")
    ref = confident_scorer(params["model"]["net"], SEED)
    ft = np.random.default_rng(0).normal(size=(400, 6)).astype(np.float32) * STD + MEAN
    np.testing.assert_allclose(scorer.stream_probs(ft), ref.stream_probs(ft), atol=1e-7)
    np.testing.assert_array_equal(scorer.mean, MEAN)


def test_load_scorer_refuses_foreign_files(tmp_path: Path, params: dict[str, Any]) -> None:
    with pytest.raises(ModelFileError, match="dvc repro train"):
        load_scorer(tmp_path / "missing.pt")
    bad = tmp_path / "bad.pt"
    torch.save({"weights": 1}, bad)
    with pytest.raises(ModelFileError, match="state_dict"):
        load_scorer(bad)
    net = {**params["model"]["net"], "_target_": "os.system"}
    torch.save({"state_dict": {}, "model": {"net": net}}, bad)
    with pytest.raises(ModelFileError, match=r"preempt\.models"):
        load_scorer(bad)


def test_eq1_prediction_derived_chain_and_printed_form() -> None:
    success = np.array([True, True, True, False, False, False, False])
    code = np.array([1, -1, 0, -1, -1, 1, 0])
    t = np.array([20.0, 15.0, np.nan, 16.0, 26.0, 40.0, np.nan])
    dur = np.array([30.0, 40.0, 35.0, 60.0, 70.0, 80.0, 90.0])
    c = Confusion.from_decisions(success, code, t, dur)
    r = c.rates
    expected = eq1_printed(
        r["tp"], r["fn"], r["tn"], r["fp"], r["ncs"], r["ncf"], c.mts_s, c.mtf_s, c.mtn_s
    )
    pred = eq1_prediction(c)
    assert pred["eq1_printed_s"] == pytest.approx(float(expected))
    # Eq. 1's chain: one step + expected attempt time, over P(episode ends) = TP + NCS
    cost = c.mts_s * (r["tp"] + r["ncs"]) + c.mtn_s * (r["fn"] + r["tn"])
    cost += c.mtf_s * (r["fp"] + r["ncf"])
    assert pred["derived_step1_s"] == pytest.approx((1 + cost) / (r["tp"] + r["ncs"]))
    assert pred["derived_step0_s"] == pytest.approx(cost / (r["tp"] + r["ncs"]))
    # never a Neg: P_FN = P_TN = 0 and MTN's term vanishes; Eq. 1 is still defined
    c = Confusion.from_decisions(
        success, np.where(code == -1, 0, code), np.where(code == -1, np.nan, t), dur
    )
    assert c.mtn_s is None
    r = c.rates
    expected = (1 + c.mtf_s * (r["fp"] + r["ncf"]) + c.mts_s * (r["tp"] + r["ncs"])) / (1 - r["fp"])
    assert eq1_prediction(c)["eq1_printed_s"] == pytest.approx(expected)


def test_stage_end_to_end(
    synthetic_store: Store, exported: Path, tmp_path: Path, project_root: Path
) -> None:
    store_dir = tmp_path / "store"
    synthetic_store.save(store_dir)
    stats = tmp_path / "experiment_stats.json"
    stats.write_text(json.dumps({"preemptive": {"makespan_mean_s": 50.0}}))
    params = yaml.safe_load((project_root / "params.yaml").read_text())
    params["detect"]["threshold"] = 0.6  # the untrained network decides some attempts
    params_file = tmp_path / "params.yaml"
    params_file.write_text(yaml.safe_dump(params))
    out, results, decisions = tmp_path / "detect.json", tmp_path / "frag.json", tmp_path / "d.csv"
    argv = ["detect", "--store", str(store_dir), "--model", str(exported), "--out", str(out)]
    argv += ["--results", str(results), "--decisions", str(decisions), "--params", str(params_file)]
    argv += ["--experiment-stats", str(stats), "--no-progress"]
    op_path = tmp_path / "op.json"
    assert main([*argv, "--operating-point", str(op_path)]) == 0

    metrics = json.loads(out.read_text())
    held = metrics["held_out"]
    n_reactive = len(synthetic_store.ids("reactive"))
    assert held["experiment"] == "reactive" and held["attempts"] == n_reactive
    assert sum(held["counts"].values()) == n_reactive
    assert metrics["in_sample"]["in_sample"] is True
    assert metrics["in_sample"]["attempts"] == len(synthetic_store.ids("training"))
    assert metrics["authors_detector"]["attempts"] == len(synthetic_store.ids("preemptive"))
    assert metrics["rule"]["threshold"] == 0.6

    frag = Fragment.read(results)
    rows = {r.id: r for r in frag.rows}
    for cell in ("tp", "fn", "tn", "fp", "ncs", "ncf"):
        assert rows[f"confusion_{cell}"].reproduced == held["counts"][cell]
    assert rows["mtn_s"].paper == 36.26
    assert rows["mts_s"].reproduced == pytest.approx(held["mts_s"])
    assert rows["authors_detector_mtn_s"].reproduced == pytest.approx(
        metrics["authors_detector"]["mtn_s"]
    )
    assert "detector_agreement_pct" in rows and "eq1_error_pct" in rows
    eq1 = metrics["eq1"]
    if eq1["derived_step1_s"] is not None:
        assert eq1["error_pct"] == pytest.approx(100 * (eq1["derived_step1_s"] - 50.0) / 50.0)
        assert rows["eq1_predicted_preemptive_s"].reproduced == eq1["derived_step1_s"]

    b = metrics["bounds"]
    assert b["oracle_s"] <= b["reactive_s"]
    assert b["reactive_s"] == pytest.approx(
        metrics["model_vs_experiment"]["eq9"]["derived_step0_s"]["value"]
    )
    assert rows["replay_makespan_mean_s"].reproduced == b["ours_paper_rule_s"]
    assert rows["oracle_makespan_s"].reproduced == b["oracle_s"]
    assert "eq1_authors_detector_s" in rows

    # the operating point the makespan stage reads: MTN and the conditional rates
    op = json.loads(op_path.read_text())
    assert op == metrics["operating_point"] and op["mtn_s"] == pytest.approx(held["mtn_s"])
    c = held["counts"]
    assert op["neg_given_failure"] == pytest.approx(c["tn"] / (c["tn"] + c["fp"] + c["ncf"]))
    PredictorRates(**{k: v for k, v in op.items() if k.endswith(("success", "failure"))})

    table = pd.read_csv(decisions)
    ours = table[(table["source"] == "ours") & (table["set"] == "reactive")]
    assert len(ours) == n_reactive
    assert (ours["code"] != 0).sum() == n_reactive - held["counts"]["ncs"] - held["counts"]["ncf"]
    assert set(table["set"]) == {"reactive", "training", "preemptive"}


def test_stage_without_model_reconstructs_the_authors_detector(
    synthetic_store: Store, tmp_path: Path, project_root: Path
) -> None:
    store_dir = tmp_path / "store"
    synthetic_store.save(store_dir)
    out, results = tmp_path / "detect.json", tmp_path / "frag.json"
    argv = ["detect", "--store", str(store_dir), "--out", str(out), "--results", str(results)]
    argv += ["--decisions", str(tmp_path / "d.csv"), "--params", str(project_root / "params.yaml")]
    argv += ["--experiment-stats", str(tmp_path / "none.json"), "--no-progress"]
    assert main(argv) == 0
    ids = [r.id for r in Fragment.read(results).rows]
    assert ids == ["authors_detector_mtn_s", "authors_first_output_after_contact_s"]
    metrics = json.loads(out.read_text())
    assert "held_out" not in metrics
    # the lag is measured on the store: first live output minus contact index
    authors = metrics["authors_detector"]
    attempts = synthetic_store.attempts
    rec = attempts[
        (attempts["experiment"] == "preemptive") & (attempts["detector_first_index"] >= 0)
    ]
    lag = (rec["detector_first_index"] - rec["contact_index"])[rec["contact_index"] >= 0]
    assert authors["first_output_after_contact_samples"] == float(lag.median())
