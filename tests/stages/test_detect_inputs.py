"""Stage `detect`'s inputs as a user's files (issue 28): a missing or wrong --store, a
model of another window or with weights that are not finite, a malformed
--experiment-stats: each one line, exit 2, nothing written."""

from __future__ import annotations

import io
import json
import os
import zipfile
from pathlib import Path

import numpy as np
import pytest
import torch
from builders import export_confident, params_file, synthetic_detect_store

from preempt import config
from preempt.cli import main
from preempt.paths import PROJECT_ROOT

SEED = 6


@pytest.fixture(scope="module")
def store_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("detect_inputs")
    synthetic_detect_store(folder / "data").save(folder / "store")
    return folder / "store"


@pytest.fixture(scope="module")
def model(tmp_path_factory: pytest.TempPathFactory) -> Path:
    params = config.load_params(PROJECT_ROOT / "params.yaml")
    return export_confident(params, SEED, tmp_path_factory.mktemp("model"))


def _run(tmp_path: Path, store: Path, *extra: str, params: Path | None = None) -> int:
    argv = ["detect", "--store", str(store), "--out", str(tmp_path / "detect.json")]
    argv += ["--decisions", str(tmp_path / "d.csv"), "--headline", str(tmp_path / "h.json")]
    argv += ["--params", str(params or PROJECT_ROOT / "params.yaml"), "--no-progress"]
    argv += ["--experiment-stats", str(tmp_path / "none.json"), *extra]
    return main(argv)


def _one_error(caplog: pytest.LogCaptureFixture, tmp_path: Path) -> str:
    errors = [r.getMessage() for r in caplog.records if r.levelname == "ERROR"]
    assert len(errors) == 1 and "\n" not in errors[0] and "Traceback" not in caplog.text
    assert not (tmp_path / "detect.json").exists()
    return errors[0]


@pytest.mark.parametrize("kind", ["missing", "file", "empty folder", "fifo meta"])
def test_a_missing_or_wrong_store_is_one_line(
    kind: str, tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    store = tmp_path / "store"
    if kind == "file":
        store.write_text("not a store")
    elif kind == "empty folder":
        store.mkdir()
    elif kind == "fifo meta":
        store.mkdir()
        os.mkfifo(store / "store.json")
    assert _run(tmp_path, store) == 2
    assert _one_error(caplog, tmp_path).startswith(f"--store {store}")


def test_a_model_of_another_window_is_one_line(
    store_dir: Path, model: Path, tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    params = params_file(tmp_path, {"data": {"window": 300}})
    assert _run(tmp_path, store_dir, "--model", str(model), params=params) == 2
    message = _one_error(caplog, tmp_path)
    assert "the model's window is 350 samples, params data.window is 300" in message


def test_a_model_with_infinite_weights_is_refused(
    store_dir: Path, model: Path, tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    checkpoint = torch.load(model / "model.pt", weights_only=True)
    for key, tensor in checkpoint["state_dict"].items():
        if key.endswith("weight"):  # the network's, not the normalisation's mean and std
            tensor.fill_(float("inf"))
    torch.save(checkpoint, tmp_path / "model.pt")
    assert _run(tmp_path, store_dir, "--model", str(tmp_path / "model.pt")) == 2
    assert "probabilities are not finite" in _one_error(caplog, tmp_path)


@pytest.mark.parametrize(
    ("content", "named"),
    [
        ("[" * 100_000 + "]" * 100_000, "nested deeper than"),
        ('{"preemptive": {"makespan_mean_s": NaN}}', "no NaN"),
        ('{"reactive": {}}', "expected preemptive.makespan_mean_s"),
    ],
)
def test_a_malformed_experiment_stats_is_one_line(
    content: str, named: str, store_dir: Path, tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    stats = tmp_path / "stats.json"
    stats.write_text(content)
    assert _run(tmp_path, store_dir, "--experiment-stats", str(stats)) == 2
    assert named in _one_error(caplog, tmp_path)


def test_a_valid_stats_file_still_reads(store_dir: Path, tmp_path: Path) -> None:
    stats = tmp_path / "stats.json"
    stats.write_text(json.dumps({"preemptive": {"makespan_mean_s": 50.0}}))
    assert _run(tmp_path, store_dir, "--experiment-stats", str(stats)) == 0


def _huge_npz(path: Path) -> Path:
    """An .npz whose one array's header declares 8 TB it does not hold."""
    header = io.BytesIO()
    np.lib.format.write_array_header_1_0(
        header, {"descr": "<f8", "fortran_order": False, "shape": (10**12,)}
    )
    with zipfile.ZipFile(path, "w") as archive:
        archive.writestr("weights.npy", header.getvalue() + b"\0" * 64)
    return path


@pytest.mark.parametrize("kind", ["huge npz", "fifo"])
def test_a_hostile_model_file_is_one_line(
    kind: str, store_dir: Path, tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    if kind == "fifo":
        path = tmp_path / "model.pt"
        os.mkfifo(path)
        named = "a FIFO (named pipe), not a regular file"
    else:
        path = _huge_npz(tmp_path / "model.npz")
        named = "declares 8,000,000,000,000 bytes but holds"
    assert _run(tmp_path, store_dir, "--model", str(path)) == 2
    assert named in _one_error(caplog, tmp_path)
