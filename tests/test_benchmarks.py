"""The benchmarks: every module runs at its tiny size, and the runner's bookkeeping."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest
import torch
from torch.utils.flop_counter import FlopCounterMode

from preempt.errors import UserError
from preempt.models.fcn import DilatedFCN
from preempt.paths import PROJECT_ROOT

# benchmarks/ is a top-level package beside src/, not installed: `pytest` (unlike
# `python -m benchmarks`) does not have the project root on sys.path
sys.path.insert(0, str(PROJECT_ROOT))
import benchmarks.__main__ as runner
from benchmarks.bench_flops import stream_macs
from benchmarks.bench_pipeline import measure, timed_dvc
from benchmarks.common import entry, is_entry

#: cheap enough for `make check` at the tiny size; the others train, simulate or spawn dvc
FAST = frozenset({"bench_detect", "bench_makespan", "bench_policy"})


def _lane(name: str) -> object:
    return pytest.param(name, marks=() if name in FAST else pytest.mark.slow)


@pytest.mark.parametrize("name", [_lane(n) for n in runner.names()])
def test_every_benchmark_runs_at_the_tiny_size(name: str) -> None:
    rows = runner.run_module(name, tiny=True)
    assert rows, f"{name} wrote no entries"
    assert all(is_entry(r) and r["bench"] == name for r in rows), rows


def test_the_module_list_is_every_bench_file() -> None:
    here = Path(runner.__file__).parent
    assert runner.names() == sorted(p.stem for p in here.glob("bench_*.py"))
    assert "bench_flops" in runner.names()


def test_merge_replaces_the_modules_run_and_keeps_the_others() -> None:
    old = [
        {**entry("a", 1.0, "s"), "bench": "bench_x"},
        {**entry("gone", 1.0, "s"), "bench": "bench_x"},
        {**entry("b", 2.0, "s"), "bench": "bench_y"},
        entry("c", 3.0, "s"),  # written before rows named their module: replaced by name
    ]
    new = [{**entry("a", 5.0, "s"), "bench": "bench_x"}, {**entry("c", 6.0, "s"), "bench": "z"}]
    assert runner.merged(old, new) == [old[2], *new]


def test_an_unknown_module_is_one_user_error() -> None:
    with pytest.raises(UserError, match="no module 'bench_nope'; choose from bench_"):
        runner.main(["bench_nope"])


def test_tiny_runs_write_no_results(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(runner, "RESULTS", tmp_path / "results.json")
    assert runner.main(["--tiny", "bench_makespan"]) == 0
    assert not (tmp_path / "results.json").exists()
    assert runner.main(["bench_makespan"]) == 0  # not tiny: 1e6 episodes, under a second
    rows = json.loads((tmp_path / "results.json").read_text())
    assert {r["name"] for r in rows} == {"montecarlo_1e6_s", "montecarlo_1e6_hard_task_s"}


@pytest.mark.parametrize(
    "net",
    [{}, {"filters": (8, 12, 4), "kernels": (3, 5, 2), "dilations": (1, 2, 4), "pool": 3}],
)
def test_stream_macs_match_torch_flop_counter(net: dict) -> None:
    model = DilatedFCN(**net)
    x = torch.randn(1, 6, 2000)
    with FlopCounterMode(display=False) as forward:
        model.forward_stream(x)
    assert forward.get_total_flops() == 2 * stream_macs(model, 2000)
    with FlopCounterMode(display=False) as both:
        model.forward_stream(x).sum().backward()
    # backward = input and weight gradients (none for the first layer's input): ~2 x forward
    assert both.get_total_flops() == pytest.approx(3 * forward.get_total_flops(), rel=0.02)


def test_entries_must_be_finite_numbers() -> None:
    assert is_entry(entry("x", 1.0, "s", note="why"))
    assert not is_entry(entry("x", float("nan"), "s"))
    assert not is_entry({**entry("x", 1.0, "s"), "extra": 1})


@pytest.mark.slow
def test_a_stale_pipeline_reports_status_and_why(tmp_path: Path) -> None:
    (tmp_path / "dvc.yaml").write_text("stages:\n  s:\n    cmd: echo > o\n    outs: [o]\n")
    timed_dvc(tmp_path, "init", "--no-scm", "--quiet")
    rows = measure(tmp_path, repeat=1)
    assert [r["name"] for r in rows] == ["dvc_status_s"]
    assert rows[0]["note"].startswith("repro_noop_s not measured: 1 stages not up to date")
