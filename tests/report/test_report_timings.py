"""The hashed report outputs are a function of the science, not of the clock.

results.json, metrics.json and headline.json are checked byte for byte by the golden
check (tests/golden.py); a training's seconds differ from machine to machine, so a row
that quoted them made CI fail where two runs on one box agreed. Only results.md (listed
as unhashed, with its reason) may show them.
"""

from __future__ import annotations

import shlex
from dataclasses import asdict
from pathlib import Path
from typing import Any

import yaml

from preempt import config
from preempt.paths import PROJECT_ROOT
from preempt.report import rows as results
from preempt.stages import report as stage


def _report_inputs() -> list[tuple[str, Path]]:
    """The report stage's --input pairs as dvc.yaml gives them."""
    cmd = yaml.safe_load((PROJECT_ROOT / "dvc.yaml").read_text())["stages"]["report"]["cmd"]
    words = shlex.split(cmd)
    pairs = [words[i + 1] for i, w in enumerate(words) if w == "--input"]
    return [(key, PROJECT_ROOT / path) for key, path in (p.split("=", 1) for p in pairs)]


def _shift_clock(value: Any, timed: bool = False) -> Any:
    """Every number under a key that names wall-clock seconds, changed."""
    if isinstance(value, dict):
        return {k: _shift_clock(v, timed or "wall_s" in k) for k, v in value.items()}
    if isinstance(value, list):
        return [_shift_clock(v, timed) for v in value]
    if timed and isinstance(value, int | float) and not isinstance(value, bool):
        return value * 1.7 + 13.0
    return value


def _hashed(metrics: dict[str, Any], params: dict[str, Any]) -> tuple[Any, Any, Any]:
    table = results.merge(stage.build(metrics, params))
    rows = [asdict(r) for r in table.rows]
    return rows, results.keyed(table), results.headline(table)


def test_training_seconds_reach_no_hashed_output() -> None:
    metrics = stage.read_inputs(_report_inputs())
    params = config.load_params(PROJECT_ROOT / "params.yaml")
    shifted = {key: _shift_clock(m) for key, m in metrics.items()}
    for m in shifted.values():  # seconds a stage might add back, which no row may quote
        m["wall_s"] = {"total": 123.0}
    assert shifted != metrics
    before, after = _hashed(metrics, params), _hashed(shifted, params)
    names = ("results.json", "metrics.json", "headline.json")
    for name, a, b in zip(names, before, after, strict=True):
        if name == "results.json":
            moved = [f"{x['id']}: {x['note']}" for x, y in zip(a, b, strict=True) if x != y]
            assert not moved, f"{name} rows that quote seconds:\n" + "\n".join(moved)
        assert a == b, name
