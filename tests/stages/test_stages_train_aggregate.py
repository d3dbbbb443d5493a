"""`preempt train_aggregate` on hand-made sweep folders: grouping, mean ± SD, the files."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml

from preempt import cli


def _job(sweep: Path, name: str, overrides: list[str], metrics: dict) -> None:
    job = sweep / name
    (job / ".hydra").mkdir(parents=True)
    (job / ".hydra" / "overrides.yaml").write_text(yaml.safe_dump(overrides))
    (job / "metrics.json").write_text(json.dumps(metrics))


def test_jobs_are_grouped_by_their_overrides_and_summarised(tmp_path: Path) -> None:
    sweep = tmp_path / "sweep"
    for k, (model, seed, auc) in enumerate([("a", 0, 0.8), ("a", 1, 0.9), ("b", 0, 0.7)]):
        metrics = {"model": model, "seed": seed, "val_window_auc": auc, "parameters": 10}
        _job(sweep, str(k), [f"model={model}", f"seed={seed}", "train=ci"], metrics)
    out = tmp_path / "out"
    assert cli.main(["train_aggregate", str(sweep), "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    configs = {c["config"]: c for c in summary["configurations"]}
    assert set(configs) == {"model=a", "model=b"}  # train=ci is shared: not a label
    assert configs["model=a"]["seeds"] == 2
    assert configs["model=a"]["val_window_auc_mean"] == pytest.approx(0.85)
    assert configs["model=b"]["val_window_auc_sd"] is None  # one seed: no SD
    assert (out / "summary.md").read_text().splitlines()[2:] == [
        "| model=a | 2 | 0.85 ± 0.071 | 10 ± 0 |",
        "| model=b | 1 | 0.7 | 10 |",
    ]
    assert len(summary["jobs"]) == 3 and (out / "summary.csv").is_file()
    assert (out / "summary.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_a_folder_without_jobs_is_one_line_naming_it(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    assert cli.main(["train_aggregate", str(tmp_path), "--out", str(tmp_path)]) == 2
    (message,) = [r.getMessage() for r in caplog.records if r.levelname == "ERROR"]
    assert message.startswith(f"{tmp_path}: no */metrics.json")
