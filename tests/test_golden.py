"""The golden byte check itself: it names each output that changed, appeared or vanished."""

from __future__ import annotations

from pathlib import Path

import yaml
from golden import (
    differences,
    expected_outputs,
    lock_outputs,
    numerics_probe,
    read_golden,
    write_golden,
)

LOCK = {
    "schema": "2.0",
    "stages": {
        "train": {
            "cmd": "preempt train",
            "outs": [
                {"path": "models", "md5": "aaa.dir", "size": 3, "nfiles": 2},
                {"path": "metrics/train.json", "md5": "bbb", "size": 1},
            ],
        },
        "report": {"cmd": "preempt report", "outs": [{"path": "r.json", "md5": "ccc"}]},
    },
}


def _lock(tmp_path: Path, stages: dict) -> Path:
    path = tmp_path / "dvc.lock"
    path.write_text(yaml.safe_dump({"schema": "2.0", "stages": stages}))
    return path


def test_lock_outputs_lists_every_out(tmp_path: Path) -> None:
    outputs = lock_outputs(_lock(tmp_path, LOCK["stages"]))
    assert outputs == {"metrics/train.json": "bbb", "models": "aaa.dir", "r.json": "ccc"}


def test_unchanged_outputs_pass_and_unhashed_are_skipped(tmp_path: Path) -> None:
    golden_file = tmp_path / "golden.json"
    actual = lock_outputs(_lock(tmp_path, LOCK["stages"]))
    write_golden(actual, {"metrics/train.json": "wall-clock field"}, golden_file)
    golden = read_golden(golden_file)
    assert "metrics/train.json" not in golden["outputs"]
    assert differences(actual, golden) == []
    assert differences(actual | {"metrics/train.json": "changed"}, golden) == []


def test_each_changed_new_or_missing_output_is_named(tmp_path: Path) -> None:
    golden_file = tmp_path / "golden.json"
    actual = lock_outputs(_lock(tmp_path, LOCK["stages"]))
    write_golden(actual, {}, golden_file)
    golden = read_golden(golden_file)
    changed = actual | {"models": "zzz.dir", "new.csv": "ddd"}
    del changed["r.json"]
    lines = differences(changed, golden)
    assert lines == [
        "models: md5 zzz.dir, golden aaa.dir",
        "new.csv: a new output, not in the golden file",
        "r.json: in the golden file, but the pipeline did not write it",
    ]


def test_an_unhashed_output_that_vanished_is_named(tmp_path: Path) -> None:
    golden = {"outputs": {}, "unhashed": {"gone.json": "timings"}}
    assert differences({}, golden) == [
        "gone.json: listed as unhashed, but the pipeline no longer writes it"
    ]


def test_each_machine_is_checked_against_its_own_numerics(tmp_path: Path) -> None:
    """Another CPU rounds differently: its set is added beside the main one and chosen
    by the probe; an unknown probe is checked against the main set."""
    golden_file = tmp_path / "golden.json"
    main = lock_outputs(_lock(tmp_path, LOCK["stages"]))
    write_golden(main, {}, golden_file, probe="cpu_a")
    other = main | {"models": "other.dir"}
    write_golden(other, {}, golden_file, probe="cpu_b", add_machine=True)
    golden = read_golden(golden_file)
    assert golden["outputs"] == main and golden["machines"] == {"cpu_b": other}
    assert differences(other, golden, "cpu_b") == []
    assert differences(main, golden, "cpu_a") == differences(main, golden, "cpu_c") == []
    assert differences(other, golden, "cpu_c") == ["models: md5 other.dir, golden aaa.dir"]
    assert "numerics cpu_b" in expected_outputs(golden, "cpu_b")[1]
    assert "main set (numerics cpu_a)" in expected_outputs(golden, "cpu_c")[1]
    # a change of results makes the run the main set and drops the stale machines
    write_golden(other | {"r.json": "new"}, {}, golden_file, probe="cpu_b")
    assert read_golden(golden_file)["machines"] == {}


def test_the_numerics_probe_is_stable() -> None:
    probe = numerics_probe()
    assert probe == numerics_probe() and len(probe) == 12


def test_the_committed_golden_file_is_well_formed() -> None:
    golden = read_golden()
    assert set(golden) == {"outputs", "probe", "machines", "unhashed"}
    assert golden["outputs"], "the golden file lists no output"
    assert all(isinstance(v, str) and v for v in golden["unhashed"].values())
    assert not set(golden["outputs"]) & set(golden["unhashed"])
    for probe, outputs in golden["machines"].items():
        assert probe != golden["probe"] and set(outputs) == set(golden["outputs"]), probe
