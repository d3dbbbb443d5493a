"""The parameter schema: a wrong type, a missing or unknown key is one line, at compose time."""

from __future__ import annotations

import copy
from pathlib import Path

import pytest
import yaml

from preempt import cli, config
from preempt.paths import PROJECT_ROOT


@pytest.fixture(scope="module")
def params() -> dict:
    return yaml.safe_load((PROJECT_ROOT / "params.yaml").read_text())


@pytest.mark.parametrize(
    ("override", "says"),
    [
        ("train.trainer.max_epochs=abc", "train.trainer.max_epochs"),
        ("data.window=abc", "data.window"),
        ("model=doesnotexist", "model/doesnotexist"),
        ("+detect.thresold=0.5", "detect.thresold"),
        ("train.trainer.max_epochs=2.5", "train.trainer.max_epochs"),
    ],
)
def test_compose_refuses_a_bad_override_naming_the_key(override: str, says: str) -> None:
    with pytest.raises(config.ConfigError, match=says) as err:
        config.compose([override])
    assert "\n" not in str(err.value)


def test_compose_params_writes_nothing_on_a_bad_override(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    out = tmp_path / "params.yaml"
    code = cli.main(["compose_params", "train.trainer.max_epochs=abc", "--out", str(out)])
    assert code == 2 and not out.exists()
    assert "train.trainer.max_epochs" in caplog.text


def _mutated(params: dict, path: str, value: object) -> dict:
    out = copy.deepcopy(params)
    *parents, leaf = path.split(".")
    node = out
    for key in parents:
        node = node[key]
    if value is KeyError:
        del node[leaf]
    else:
        node[leaf] = value
    return out


@pytest.mark.parametrize(
    ("path", "value", "says"),
    [
        ("detect.threshold", KeyError, "missing key detect.threshold"),
        ("train.resume", "false", "train.resume: 'false' is a string"),
        ("detect.threshold", "0.9", "detect.threshold: '0.9' is a string"),
        ("stats.bootstrap_resamples", [1], "stats.bootstrap_resamples"),
        ("dataset.stroe", "x", "dataset.stroe"),
    ],
)
def test_a_stage_refuses_a_bad_params_file_at_start(
    params: dict, tmp_path: Path, path: str, value: object, says: str
) -> None:
    bad = tmp_path / "params.yaml"
    bad.write_text(yaml.safe_dump(_mutated(params, path, value)))
    with pytest.raises(config.ConfigError, match=says) as err:
        config.load_params(bad)
    assert str(bad) in str(err.value) and "\n" not in str(err.value)


def test_every_conf_option_fits_the_schema() -> None:
    for group in ("model", "train", "ablation", "zoo", "dataset"):
        for option in sorted((PROJECT_ROOT / "conf" / group).glob("*.yaml")):
            config.compose([f"{group}={option.stem}"])
