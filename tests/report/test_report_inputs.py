"""The report stage's inputs (issue 28): every key known and given, each file bounded and
strict JSON, a file of the wrong stage or a string where a number belongs is one line."""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest
import yaml

from preempt import cli, config
from preempt.errors import UserError
from preempt.paths import PROJECT_ROOT
from preempt.stages import report

PARAMS = PROJECT_ROOT / "params.yaml"


def _dvc_inputs() -> dict[str, Path]:
    """The report stage's --input pairs as dvc.yaml names them (committed metrics)."""
    cmd = yaml.safe_load((PROJECT_ROOT / "dvc.yaml").read_text())["stages"]["report"]["cmd"]
    pairs = [w.split("=", 1) for w in cmd.split() if "=" in w and not w.startswith("--")]
    return {k: PROJECT_ROOT / v for k, v in pairs}


def _run(tmp_path: Path, inputs: dict[str, Path]) -> int:
    out = [f"--{k}={tmp_path / k}" for k in ("json", "md", "metrics", "headline")]
    flags = [a for k, p in inputs.items() for a in ("--input", f"{k}={p}")]
    return cli.main(["report", *flags, "--params", str(PARAMS), *out])


def _one_error(caplog: pytest.LogCaptureFixture) -> str:
    errors = [r.getMessage() for r in caplog.records if r.levelname == "ERROR"]
    assert len(errors) == 1 and "\n" not in errors[0] and "Traceback" not in caplog.text
    return errors[0]


def test_the_known_keys_are_dvc_yamls() -> None:
    given = set(_dvc_inputs())
    assert set(report.KNOWN_KEYS) <= given
    assert all(k.startswith(report.EXTRA_PREFIX) for k in given - set(report.KNOWN_KEYS))


def test_an_unknown_key_is_refused_with_the_known_ones(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    assert _run(tmp_path, {**_dvc_inputs(), "detcet": PARAMS}) == 2
    message = _one_error(caplog)
    assert "'detcet': no section reads it" in message and "experiment_stats, makespan" in message


def test_a_missing_key_is_named(tmp_path: Path, caplog: pytest.LogCaptureFixture) -> None:
    inputs = _dvc_inputs()
    del inputs["zoo"], inputs["makespan"]
    assert _run(tmp_path, inputs) == 2
    assert "--input makespan=PATH --input zoo=PATH missing" in _one_error(caplog)
    assert not (tmp_path / "json").exists()


@pytest.mark.parametrize(
    ("content", "named"),
    [
        ('{"preemptive": NaN}', "strict JSON has no NaN"),
        ("[" * 50_000 + "]" * 50_000, "nested deeper than"),
        ("[1, 2]", "must be a JSON object"),
        ('{"a": 1, "a": 2}', "appears twice"),
    ],
)
def test_a_malformed_metrics_file_is_one_line(
    tmp_path: Path, caplog: pytest.LogCaptureFixture, content: str, named: str
) -> None:
    bad = tmp_path / "detect.json"
    bad.write_text(content)
    assert _run(tmp_path, {**_dvc_inputs(), "detect": bad}) == 2
    message = _one_error(caplog)
    assert message.startswith("report: --input detect: cannot read metrics") and named in message


@pytest.mark.parametrize("kind", ["fifo", "device"])
def test_a_fifo_or_device_is_refused_unread(
    tmp_path: Path, caplog: pytest.LogCaptureFixture, kind: str
) -> None:
    path = Path("/dev/zero")
    if kind == "fifo":
        path = tmp_path / "detect.json"
        os.mkfifo(path)
    assert _run(tmp_path, {**_dvc_inputs(), "detect": path}) == 2
    assert "not a regular file" in _one_error(caplog)


def _metrics() -> dict[str, object]:
    return {k: json.loads(p.read_text()) for k, p in _dvc_inputs().items()}


def test_the_wrong_stages_file_for_a_key_is_one_line() -> None:
    metrics = _metrics()
    metrics["detect"] = metrics["zoo"]
    with pytest.raises(UserError, match="section detect cannot read --input detect"):
        report.build(metrics, config.load_params(PARAMS))


def test_a_string_where_a_number_belongs_is_one_line() -> None:
    metrics = _metrics()
    metrics["makespan"]["reactive"]["derived_s"] = "fast"  # type: ignore[index]
    with pytest.raises(UserError, match="section makespan cannot read --input makespan"):
        report.build(metrics, config.load_params(PARAMS))
