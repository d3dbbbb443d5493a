"""`preempt figure`'s --input files read bounded (issue 28): a FIFO, a device, deep or
non-strict JSON, a CSV pandas cannot parse, a folder that is not a store: one line
naming the key, exit 2, nothing drawn."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from preempt.cli import main
from preempt.paths import PROJECT_ROOT

PARAMS = str(PROJECT_ROOT / "params.yaml")


def _figure(tmp_path: Path, name: str, **inputs: Path) -> int:
    flags = [a for k, p in inputs.items() for a in ("--input", f"{k}={p}")]
    return main(["figure", name, "--out", str(tmp_path / "fig"), "--params", PARAMS, *flags])


def _one_error(caplog: pytest.LogCaptureFixture, tmp_path: Path) -> str:
    errors = [r.getMessage() for r in caplog.records if r.levelname == "ERROR"]
    assert len(errors) == 1 and "\n" not in errors[0] and "Traceback" not in caplog.text
    assert not list(tmp_path.glob("fig*"))
    return errors[0]


@pytest.mark.parametrize(
    ("content", "named"),
    [
        ("[" * 100_000 + "]" * 100_000, "nested deeper than"),
        ('{"reactive": NaN}', "no NaN"),
        ("", "not valid JSON"),
    ],
)
def test_a_bad_json_input_is_one_line(
    content: str, named: str, tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    bad = tmp_path / "makespan.json"
    bad.write_text(content)
    assert _figure(tmp_path, "fig3a_mjp_reactive", makespan=bad) == 2
    message = _one_error(caplog, tmp_path)
    assert (
        message.startswith("preempt figure fig3a_mjp_reactive: --input makespan: ")
        and named in message
    )


@pytest.mark.parametrize("kind", ["fifo", "device"])
def test_a_fifo_or_device_input_is_refused_unread(
    kind: str, tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    path = Path("/dev/zero")
    if kind == "fifo":
        path = tmp_path / "makespan.json"
        os.mkfifo(path)
    assert _figure(tmp_path, "fig3a_mjp_reactive", makespan=path) == 2
    assert "not a regular file" in _one_error(caplog, tmp_path)


def test_a_csv_pandas_cannot_parse_is_one_line(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    sweep = tmp_path / "sweep.csv"
    sweep.write_text('a,b\n1,2\n3,4,5,6\n"open\n')
    stats = PROJECT_ROOT / "metrics" / "experiment_stats.json"
    assert _figure(tmp_path, "fig6_sweep", sweep=sweep, stats=stats) == 2
    assert "--input sweep: " in _one_error(caplog, tmp_path)


def test_a_folder_that_is_not_a_store_is_one_line(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    store = tmp_path / "store"
    store.mkdir()
    assert _figure(tmp_path, "fig5abc_detector_traces", store=store) == 2
    assert f"{store}: no readable store" in _one_error(caplog, tmp_path)
