"""Stage `detect` end to end: a tiny model exported as `preempt train` does, a synthetic
store; its rows as the report builds them from the stage's metrics."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pandas as pd
import pytest
import yaml
from builders import export_confident, synthetic_detect_store

from preempt import config
from preempt.cli import main
from preempt.data.store import Store
from preempt.makespan.params import PredictorRates
from preempt.report import detect as report

#: a seed whose confident untrained network gives Pos, Neg and none on the synthetic
#: reactive attempts at threshold 0.6 (so every part of the stage has something to count)
SEED = 6


@pytest.fixture(scope="module")
def synthetic_store(tmp_path_factory: pytest.TempPathFactory) -> Store:
    return synthetic_detect_store(tmp_path_factory.mktemp("synthetic_detect"))


@pytest.fixture(scope="module")
def exported(tmp_path_factory: pytest.TempPathFactory, project_root: Path) -> Path:
    params = config.load_params(project_root / "params.yaml")
    return export_confident(params, SEED, tmp_path_factory.mktemp("model"))


def _rows(metrics: dict[str, Any]) -> list[Any]:
    return report.fragment({"detect": metrics}, {}).rows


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
    out, decisions = tmp_path / "detect.json", tmp_path / "d.csv"
    argv = ["detect", "--store", str(store_dir), "--model", str(exported), "--out", str(out)]
    argv += ["--decisions", str(decisions), "--params", str(params_file)]
    argv += ["--experiment-stats", str(stats), "--no-progress"]
    argv += ["--headline", str(tmp_path / "headline.json")]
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

    rows = {r.id: r for r in _rows(metrics)}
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
    # the headline DVC lists: Eq. 1 and its error, as in the metrics
    assert json.loads((tmp_path / "headline.json").read_text()) == {
        "detect_eq1_s": eq1["derived_step1_s"],
        "detect_err_pct": eq1["error_pct"],
    }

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
    out = tmp_path / "detect.json"
    argv = ["detect", "--store", str(store_dir), "--out", str(out)]
    argv += ["--decisions", str(tmp_path / "d.csv"), "--params", str(project_root / "params.yaml")]
    argv += ["--experiment-stats", str(tmp_path / "none.json"), "--no-progress"]
    argv += ["--headline", str(tmp_path / "headline.json")]
    assert main(argv) == 0
    metrics = json.loads(out.read_text())
    ids = [r.id for r in _rows(metrics)]
    assert ids == ["authors_detector_mtn_s", "authors_first_output_after_contact_s"]
    assert "held_out" not in metrics
    headline = json.loads((tmp_path / "headline.json").read_text())
    assert headline == {"detect_eq1_s": None, "detect_err_pct": None}  # no model, no Eq. 1
    # the lag is measured on the store: first live output minus contact index
    authors = metrics["authors_detector"]
    attempts = synthetic_store.attempts
    rec = attempts[
        (attempts["experiment"] == "preemptive") & (attempts["detector_first_index"] >= 0)
    ]
    lag = (rec["detector_first_index"] - rec["contact_index"])[rec["contact_index"] >= 0]
    assert authors["first_output_after_contact_samples"] == float(lag.median())
