"""The makespan stage's JSON inputs through `preempt.readers` (issue 28): a FIFO, a
device, deep nesting, NaN or a repeated key is one error naming the file, before any
output is written."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from preempt.config import load_params
from preempt.makespan.params import MakespanInputError
from preempt.paths import PROJECT_ROOT
from preempt.stages.makespan import run_stage

CFG = load_params(PROJECT_ROOT / "params.yaml")["makespan"]
STATS = PROJECT_ROOT / "metrics" / "experiment_stats.json"


def _input(tmp_path: Path, kind: str) -> Path:
    path = tmp_path / "in.json"
    if kind == "device":
        return Path("/dev/zero")
    if kind == "fifo":
        os.mkfifo(path)
        return path
    path.write_text(
        {
            "deep": "[" * 100_000 + "]" * 100_000,
            "nan": '{"reactive": {"p_success": NaN}}',
            "repeated": '{"reactive": {}, "reactive": {}}',
        }[kind]
    )
    return path


@pytest.mark.parametrize(
    ("kind", "named"),
    [
        ("device", "not a regular file"),
        ("fifo", "not a regular file"),
        ("deep", "nested deeper than"),
        ("nan", "no NaN"),
        ("repeated", "appears twice"),
    ],
)
@pytest.mark.parametrize("which", ["stats", "operating point"])
def test_a_bad_json_input_is_named(which: str, kind: str, named: str, tmp_path: Path) -> None:
    bad = _input(tmp_path, kind)
    stats, point = (bad, None) if which == "stats" else (STATS, bad)
    with pytest.raises(MakespanInputError) as err:
        run_stage(stats, CFG, tmp_path / "m.json", tmp_path / "sweep.csv", point)
    assert str(err.value).startswith(f"{bad}: ") and named in str(err.value)
    assert "\n" not in str(err.value)
    assert not (tmp_path / "m.json").exists() and not (tmp_path / "sweep.csv").exists()
