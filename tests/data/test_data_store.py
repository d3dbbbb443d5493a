"""Preprocess on the synthetic dataset: the store's content, order, round trip, refusal."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from preempt import cli
from preempt.data.contact import ContactRule
from preempt.data.preprocess import Settings, build_store, detector_summary
from preempt.data.store import CONTRACT_COLUMNS, Store, StoreError
from preempt.data.synthetic import FOLDERS, SyntheticDataset
from preempt.data.validate import ValidationError, parse_file
from preempt.stages.validate import summarized

SETTINGS = Settings(experiments=dict(FOLDERS), contact=ContactRule())


@pytest.fixture(scope="module")
def store(synthetic: SyntheticDataset) -> Store:
    return build_store(synthetic.tree, SETTINGS)


def test_attempts_in_experiment_then_time_order(store: Store, synthetic: SyntheticDataset) -> None:
    expected = [rel for key in FOLDERS for rel, *_ in synthetic.attempts[key]]
    assert store.attempts["file"].tolist() == expected
    assert store.attempts.index.tolist() == list(range(len(expected)))
    for _, group in store.attempts.groupby("experiment"):
        assert group["start_time"].is_monotonic_increasing
    assert str(store.attempts["start_time"].dt.tz) == "UTC"
    assert set(CONTRACT_COLUMNS) <= set(store.attempts.columns)


def test_arrays_match_the_files(store: Store, synthetic: SyntheticDataset) -> None:
    for i, rel in enumerate(store.attempts["file"]):
        parsed, _ = parse_file(synthetic.tree / rel)
        assert parsed is not None
        a = store.attempt(i)
        assert np.array_equal(a.ft, parsed.ft)
        np.testing.assert_allclose(a.t, (parsed.time_us - parsed.time_us[0]) / 1e6)
        assert np.array_equal(a.detector, parsed.detector, equal_nan=True)
        assert a.info["n_samples"] == parsed.n_samples
        assert a.info["duration_s"] == pytest.approx(a.t[-1])
        assert bool(a.info["success"]) == (parsed.label == 1)
        assert a.info["contact_time_s"] == pytest.approx(a.t[a.info["contact_index"]])
    truth = [c for key in FOLDERS for _, _, c, _ in synthetic.attempts[key]]
    assert np.abs(store.attempts["contact_index"].to_numpy() - truth).max() <= 1


def test_detector_summary_of_preemptive_files(store: Store) -> None:
    pre = store.select("preemptive")
    assert (pre["format"] == "preemptive").all()
    lag = pre["detector_first_index"] - pre["contact_index"]
    assert (lag.abs() - 457).abs().max() <= 1
    # the synthetic detector says 0.91..0.99 for the true class from its first output
    expected = np.where(pre["success"], "success", "failure")
    assert (pre["detector_decision"] == expected).all()
    assert (pre["detector_decision_index"] == pre["detector_first_index"]).all()
    assert (pre["detector_n_outputs"] == pre["n_samples"] - pre["detector_first_index"]).all()
    rest = store.attempts[store.attempts["experiment"] != "preemptive"]
    assert (rest["detector_first_index"] == -1).all() and (
        rest["detector_decision"] == "none"
    ).all()


def test_detector_summary_thresholds() -> None:
    nan = np.nan
    det = np.array([[nan, nan], [0.6, 0.4], [0.85, 0.15], [0.05, 0.95]], dtype=np.float32)
    s = detector_summary(det, np.arange(4) * 0.02, 0.9)
    assert s["detector_first_index"] == 1 and s["detector_n_outputs"] == 3
    assert s["detector_decision"] == "failure" and s["detector_decision_index"] == 3
    assert s["detector_decision_time_s"] == pytest.approx(0.06)
    s = detector_summary(det, np.arange(4) * 0.02, 0.8)
    assert s["detector_decision"] == "success" and s["detector_decision_index"] == 2


def test_save_load_round_trip(store: Store, tmp_path: Path) -> None:
    store.save(tmp_path / "store")
    back = Store.load(tmp_path / "store")
    pd.testing.assert_frame_equal(back.attempts, store.attempts)
    for name in ("ft", "t", "detector", "offsets"):
        assert np.array_equal(getattr(back, name), getattr(store, name), equal_nan=True), name
    assert back.ft.dtype == np.float32 and back.t.dtype == np.float64
    assert [p.name for p in tmp_path.iterdir()] == ["store"]


def test_select_and_ids(store: Store, synthetic: SyntheticDataset) -> None:
    reactive = store.select("reactive")
    assert len(reactive) == len(synthetic.attempts["reactive"])
    assert store.ids("reactive").tolist() == reactive.index.tolist()
    with pytest.raises(KeyError, match="no experiment 'nope'"):
        store.select("nope")
    with pytest.raises(IndexError):
        store.attempt(store.n_attempts)


def test_inconsistent_store_is_refused(store: Store) -> None:
    with pytest.raises(StoreError, match="offsets"):
        Store(store.attempts, store.ft, store.t, store.detector, store.offsets[:-1])


def test_load_missing_store(tmp_path: Path) -> None:
    with pytest.raises(StoreError, match="run `dvc repro preprocess`"):
        Store.load(tmp_path)


def test_preprocess_refuses_bad_input_with_validate_messages(
    synthetic: SyntheticDataset, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    raw = tmp_path / "raw"
    shutil.copytree(synthetic.tree, raw)
    rel = synthetic.attempts["training"][1][0]
    lines = (raw / rel).read_bytes().split(b"\r\n")
    lines[9] = lines[9].replace(b",", b";", 1)
    (raw / rel).write_bytes(b"\r\n".join(lines)[:-7])  # and cut the last line
    with pytest.raises(ValidationError) as err:
        build_store(raw, SETTINGS)
    messages = [str(p) for p in err.value.problems]
    assert messages[0].startswith(f"{rel}:10: 8 fields, expected 9")
    assert any("last line is not terminated" in m for m in messages)
    out = tmp_path / "store"
    args = ["preprocess", "--raw", str(raw), "--out", str(out), "--params", "params.yaml"]
    capsys.readouterr()
    assert cli.main(args) == 1
    # as validate prints them: a fault repeated on several lines once, with those lines
    assert capsys.readouterr().out.splitlines() == [str(p) for p in summarized(err.value.problems)]
    assert not out.exists()


def test_unexpected_entry_in_an_experiment_folder(
    synthetic: SyntheticDataset, tmp_path: Path
) -> None:
    raw = tmp_path / "raw"
    shutil.copytree(synthetic.tree, raw)
    (raw / "Twist-Training" / "notes.txt").write_text("x")
    shutil.rmtree(raw / "Twist-Reactive-Verification")
    with pytest.raises(ValidationError) as err:
        build_store(raw, SETTINGS)
    text = str(err.value)
    assert "notes.txt:0: unexpected entry" in text and "experiment folder missing" in text


def test_preprocess_command_writes_the_store(
    synthetic: SyntheticDataset, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, project_root: Path
) -> None:
    out = tmp_path / "store"
    params = str(project_root / "params.yaml")
    assert (
        cli.main(
            ["preprocess", "--raw", str(synthetic.tree), "--out", str(out), "--params", params]
        )
        == 0
    )
    assert Store.load(out).n_attempts == sum(len(v) for v in synthetic.attempts.values())


def test_experiments_split_over_two_roots_give_the_same_store(
    synthetic: SyntheticDataset, store: Store, tmp_path: Path
) -> None:
    first, second = tmp_path / "a", tmp_path / "b"
    shutil.copytree(synthetic.tree, first)
    second.mkdir()
    moved = FOLDERS["preemptive"]
    shutil.move(first / moved, second / moved)
    split = build_store([first, second], SETTINGS)
    pd.testing.assert_frame_equal(split.attempts, store.attempts)
    np.testing.assert_array_equal(split.ft, store.ft)
    # the same root twice counts once
    again = build_store([synthetic.tree, synthetic.tree], SETTINGS)
    assert again.attempts["file"].tolist() == store.attempts["file"].tolist()


def test_an_experiment_under_two_roots_is_refused(
    synthetic: SyntheticDataset, tmp_path: Path
) -> None:
    other = tmp_path / "other"
    shutil.copytree(synthetic.tree / FOLDERS["training"], other / FOLDERS["training"])
    with pytest.raises(ValidationError, match="found under more than one root"):
        build_store([synthetic.tree, other], SETTINGS)
    with pytest.raises(ValidationError, match="experiment folder missing under"):
        build_store([other], SETTINGS)
