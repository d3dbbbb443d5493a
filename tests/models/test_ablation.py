"""The training ablation on tiny data: its jobs only fit and export, and stage
`ablation_eval` runs the paper's rule on the exported weights (`preempt.analysis.downstream`)
with the numbers the in-memory model gives, then the table and the paired comparisons."""

from __future__ import annotations

import json
import shutil
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import torch
import yaml
from PIL import Image

from preempt import config
from preempt.analysis import downstream
from preempt.cli import main as cli_main
from preempt.data.store import Store
from preempt.detect.confusion import Confusion
from preempt.detect.offline import decide
from preempt.detect.rule import DecisionRule
from preempt.detect.scorer import TorchScorer, load_scorer
from preempt.io import MARKER
from preempt.makespan.measured import eq1_prediction
from preempt.report import ablation as report_ablation
from preempt.training.fit import code_fingerprint, export, fit
from preempt.training.run import VAL_ATTEMPTS, run_one

from .conftest import tiny_params

#: the tiny sweep's arms (labels as `+ablation/arm=` names them) and their models
ARMS = {"paper_stream": "paper_fcn", "khanna_stream": "khanna_fcn"}
SEEDS = (0, 1)
#: a threshold the briefly trained networks cross, so that the rule decides
THRESHOLD = 0.55


def _in_memory(lit: Any) -> TorchScorer:
    """The scorer of a trained LightningModule as the fit left it (not through a file)."""
    mean = lit.channel_mean.detach().flatten().numpy()
    return TorchScorer(lit.model, mean, lit.channel_std.detach().flatten().numpy())


def _words(value: Any) -> list[str]:
    """Every key of a JSON value, nested."""
    if isinstance(value, dict):
        return [*value, *(w for v in value.values() for w in _words(v))]
    if isinstance(value, list):
        return [w for v in value for w in _words(v)]
    return []


def test_downstream_is_the_detect_stage_eq1_on_the_validation_attempts(
    store: Store, tmp_path: Path
) -> None:
    params = tiny_params("khanna_fcn")
    _, lit = fit(params, store, tmp_path / "w", progress=False)
    with torch.no_grad():  # sharpen the briefly trained network so that the rule decides
        lit.model.out.weight.mul_(200.0)
        lit.model.out.bias.mul_(200.0)
    export(lit, params, tmp_path)
    out = downstream.evaluate(params, store, load_scorer(tmp_path), lit.val_attempt_ids)
    n_val = len(lit.val_attempt_ids)
    assert out["val_detect_attempts"] == n_val
    assert sum(out[f"val_detect_{c}"] for c in downstream.CELLS) == n_val
    assert out["test_experiment"] == "reactive"
    assert out["test_detect_attempts"] == len(store.ids("reactive"))
    # the exported weights give what the trained module in memory gives
    assert out == downstream.evaluate(params, store, _in_memory(lit), lit.val_attempt_ids)
    # the same numbers as stage detect's own bookkeeping on the same attempts
    rule = DecisionRule.from_params(params["detect"], window=350)
    conf = Confusion.from_frame(decide(store, lit.val_attempt_ids, load_scorer(tmp_path), rule))
    assert {c: out[f"val_detect_{c}"] for c in downstream.CELLS} == conf.counts
    eq1 = eq1_prediction(conf.eq1_args(mtn_if_no_neg_s=0.0))
    assert out["val_eq1_preemptive_s"] == pytest.approx(eq1["derived_step1_s"])
    assert conf.counts["tp"] + conf.counts["fn"] + conf.counts["tn"] + conf.counts["fp"] > 0


def test_makespans_follow_eq1_and_eq9_forms() -> None:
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


def _job_params(arm: str, seed: int) -> dict[str, Any]:
    return tiny_params(ARMS[arm], f"seed={seed}")


@pytest.fixture(scope="module")
def sweep(tmp_path_factory: pytest.TempPathFactory, store_dir: Path) -> Path:
    """A sweep folder as the ablation's Hydra jobs leave it (2 arms x 2 seeds, each job
    fitted and exported by `run_one`, its overrides recorded as Hydra records them)."""
    runs = tmp_path_factory.mktemp("ablation") / "runs"
    jobs = [(arm, seed) for arm in ARMS for seed in SEEDS]
    for k, (arm, seed) in enumerate(jobs):
        job = runs / str(k)
        run_one(
            _job_params(arm, seed),
            store_dir,
            work_dir=job,
            out_dir=job / "model",
            metrics_path=job / "metrics.json",
            live_dir=None,
            progress=False,
            val_attempts_path=job / VAL_ATTEMPTS,
        )
        (job / ".hydra").mkdir()
        overrides = [f"+ablation/arm={arm}", f"seed={seed}", "ablation=ci"]
        (job / ".hydra" / "overrides.yaml").write_text(yaml.safe_dump(overrides))
    return runs


def _eval_params(tmp_path: Path) -> tuple[dict[str, Any], Path]:
    params = config.compose(["ablation=ci", f"detect.threshold={THRESHOLD}"])
    params["ablation"]["compare"] = [
        {"id": "model", "baseline": "paper_stream", "alternative": "khanna_stream"}
    ]
    path = tmp_path / "params.yaml"
    path.write_text(config.dump_params(params))
    return params, path


def test_a_sweep_job_only_fits_and_exports(sweep: Path) -> None:
    job = sweep / "0"
    assert {p.name for p in (job / "model").iterdir()} >= {"model.pt", "detector.onnx"}
    metrics = json.loads((job / "metrics.json").read_text())
    assert metrics["model"] == "paper_fcn" and "val_loss" in metrics
    assert not [w for w in _words(metrics) if "wall" in w or w.startswith(("test_", "detect"))]
    assert not any(k.startswith(("val_detect", "val_eq")) for k in metrics)
    ids = json.loads((job / VAL_ATTEMPTS).read_text())["val_attempt_ids"]
    assert len(ids) == metrics["val_attempts"]


def test_ablation_eval_runs_the_rule_on_every_exported_model(
    sweep: Path, store_dir: Path, store: Store, tmp_path: Path
) -> None:
    params, params_file = _eval_params(tmp_path)
    out = tmp_path / "metrics"
    argv = ["ablation_eval", "--store", str(store_dir), "--params", str(params_file)]
    assert cli_main([*argv, "--runs", str(sweep), "--out", str(out)]) == 0
    assert sorted(p.name for p in out.iterdir()) == [
        "comparison.json",
        "summary.csv",
        "summary.json",
        "summary.md",
    ]
    summary = json.loads((out / "summary.json").read_text())
    comparison = json.loads((out / "comparison.json").read_text())
    assert not [w for w in _words([summary, comparison]) if "wall" in w]
    configs = {c["config"]: c for c in summary["configurations"]}
    assert set(configs) == set(ARMS) and all(c["seeds"] == 2 for c in configs.values())
    rows = {(j["config"], j["seed"]): j for j in summary["jobs"]}
    assert len(rows) == len(ARMS) * len(SEEDS)
    for (arm, seed), row in rows.items():
        # the numbers the job's network gives in memory, with the stage's rule (its params)
        job = sweep / row["job"].split("/")[1]
        _, lit = fit(_job_params(arm, seed), store, job, progress=False)  # finished: resumed
        expected = downstream.evaluate(params, store, _in_memory(lit), lit.val_attempt_ids)
        assert {k: row[k] for k in row if k.startswith(("val_detect", "val_eq", "test_"))} == {
            k: v for k, v in expected.items() if k in row
        }
        assert sum(row[f"val_detect_{c}"] for c in downstream.CELLS) == len(lit.val_attempt_ids)
    decided = sum(r[f"val_detect_{c}"] for r in rows.values() for c in ("tp", "fn", "tn", "fp"))
    assert decided > 0  # the rule decided somewhere: the numbers compared are not all empty
    model = comparison["comparisons"][0]
    assert comparison["ablation"] == "ci" and model["id"] == "model"
    assert model["metrics"]["val_loss"]["seeds"] == list(SEEDS)
    assert "val_eq1_preemptive_s" in (out / "summary.md").read_text()
    inputs = {"ablation_summary": summary, "ablation_comparison": comparison}
    section = report_ablation.fragment(inputs, params).sections[0]
    assert "val_eq1_preemptive_s" in section.markdown and "fit_wall_s" not in section.markdown


def test_a_job_without_its_validation_attempts_is_one_line(
    sweep: Path, store_dir: Path, tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    runs = tmp_path / "runs"
    shutil.copytree(sweep / "0", runs / "0")
    (runs / "0" / VAL_ATTEMPTS).write_text(json.dumps({"val_attempt_ids": [0, -1]}))
    _, params_file = _eval_params(tmp_path)
    argv = ["ablation_eval", "--store", str(store_dir), "--params", str(params_file)]
    assert cli_main([*argv, "--runs", str(runs), "--out", str(tmp_path / "out")]) == 2
    (message,) = [r.getMessage() for r in caplog.records if r.levelname == "ERROR"]
    assert message.startswith(f"{runs / '0' / VAL_ATTEMPTS}: 'val_attempt_ids' must be")
    assert not (tmp_path / "out").exists()


#: what each job's export holds (the stage's output marker aside)
EXPORTED = {"model/model.pt", "model/detector.onnx", "metrics.json", VAL_ATTEMPTS,
            ".hydra/overrides.yaml"}  # fmt: skip


def _check_exports(runs: Path) -> None:
    """Each job's export holds what ablation_eval reads and nothing of the run: no
    checkpoint, log or path of the machine (so the folder hashes the same on a re-run)."""
    files = {p.relative_to(runs).as_posix() for p in runs.rglob("*") if p.is_file()}
    files = {f for f in files if not f.endswith(MARKER)}
    jobs = sorted({f.split("/")[0] for f in files}, key=int)
    assert jobs == [str(k) for k in range(6)]
    for job in jobs:
        assert {f.split("/", 1)[1] for f in files if f.startswith(job + "/")} == EXPORTED
        metrics = json.loads((runs / job / "metrics.json").read_text())
        model = runs / job / "model"
        assert metrics["exported"] == [str(model / n) for n in ("model.pt", "detector.onnx")]
        overrides = yaml.safe_load((runs / job / ".hydra" / "overrides.yaml").read_text())
        assert any(o.startswith("+ablation/arm=") for o in overrides)
        assert not [o for o in overrides if o.startswith(("+store=", "+timings="))]


@pytest.mark.slow  # over ~7 s: make test runs it, make check does not
def test_ablation_stage_fits_and_ablation_eval_tabulates(store_dir: Path, tmp_path: Path) -> None:
    """`preempt ablation` with `ablation=ci`: a real Hydra sweep (3 arms x 2 seeds, joblib
    launcher) that only fits, its seconds in the timings record; then `preempt
    ablation_eval`: the table with the downstream makespan, the comparison, the report's
    rows built from them, and the figure."""
    params = config.compose(["ablation=ci", "ablation.n_jobs=2", "ablation.threads=1"])
    params_file = tmp_path / "params.yaml"
    params_file.write_text(config.dump_params(params))
    out, runs, timings = tmp_path / "metrics", tmp_path / "runs", tmp_path / "timings.json"
    common = ["--store", str(store_dir), "--params", str(params_file), "--runs", str(runs)]
    work = ["--work-dir", str(tmp_path / "work")]
    assert cli_main(["ablation", *common, *work, "--timings", str(timings)]) == 0
    record = json.loads(timings.read_text())
    assert record["stage"] == "ablation" and record["seconds"]["total"] > 0
    assert sorted(record["seconds"]["jobs"], key=int) == [str(k) for k in range(6)]
    assert all(j["total"] > 0 for j in record["seconds"]["jobs"].values())
    for job in runs.glob("*/metrics.json"):
        assert not [w for w in _words(json.loads(job.read_text())) if "wall" in w]
    _check_exports(runs)
    assert not out.exists()  # the table is ablation_eval's
    assert cli_main(["ablation_eval", *common, "--out", str(out)]) == 0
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
    comparison = json.loads((out / "comparison.json").read_text())
    assert set(comparison) == {"ablation", "comparisons"}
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
