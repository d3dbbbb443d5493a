"""The determinism probe (tests/determinism_probe.py) on a small synthetic project."""

from __future__ import annotations

import json
from pathlib import Path

from determinism_probe import differing, main, probe

LOCK = """schema: '2.0'
stages:
  train:
    cmd: x
    outs:
    - path: metrics/train.json
      md5: 0
    - path: metrics/curves
      md5: 0.dir
    - path: models
      md5: 1.dir
    - path: results.md
      md5: 2
"""


def _project(root: Path) -> Path:
    (root / "dvc.lock").write_text(LOCK)
    (root / "metrics" / "curves").mkdir(parents=True)
    train = {"val_auc": 0.91, "fit_wall_s": 552.0, "mts_s": 41.0, "bounds": {"time": "a note"}}
    train["wall_s"] = {"total": 3.0, "folds": [1.0, 2.0]}
    (root / "metrics" / "train.json").write_text(json.dumps(train))
    (root / "metrics" / "curves" / "loss.tsv").write_text("step\ttimestamp\tloss\n1\t9\t0.5\n")
    (root / "metrics" / "curves" / "ckpt.bin").write_bytes(b"dirpath=" + str(root).encode())
    table = "Text | not a table\n\n| arm | `fit_wall_s` |\n| --- | ---: |\n"
    (root / "results.md").write_text(table)
    return root


def test_probe_finds_clock_fields_candidates_and_host_paths(tmp_path: Path) -> None:
    report = probe(_project(tmp_path))
    assert sorted(report["files"]) == [
        "metrics/curves/ckpt.bin",
        "metrics/curves/loss.tsv",
        "metrics/train.json",
        "results.md",
    ]
    assert report["clock"] == {
        "metrics/curves/loss.tsv": ["timestamp"],
        "metrics/train.json": ["fit_wall_s", "wall_s.total", "wall_s.folds[]"],
        "results.md": ["fit_wall_s"],
    }
    assert report["seconds"] == {"metrics/train.json": ["mts_s"]}  # a string is no reading
    assert report["host"] == {"metrics/curves/ckpt.bin": [f"the path {tmp_path.resolve()}"]}
    assert report["absent"] == ["models"]


def test_diff_names_the_files_that_differ(tmp_path: Path, capsys) -> None:
    a = {"x": "1", "y": "2", "z": "3"}
    assert differing(a, {"x": "1", "y": "9", "w": "4"}) == ["w", "y", "z"]
    first = tmp_path / "a.json"
    main([str(_project(tmp_path)), "--json", str(first)])
    second = tmp_path / "b.json"
    (tmp_path / "metrics" / "curves" / "loss.tsv").write_text("step\tloss\n1\t0.5\n")
    main([str(tmp_path), "--json", str(second)])
    capsys.readouterr()
    assert main(["--diff", str(first), str(second)]) == 0
    assert capsys.readouterr().out == "metrics/curves/loss.tsv\n"
