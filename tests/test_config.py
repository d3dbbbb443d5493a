"""params.yaml is the composition of conf/, and the loader's errors name the fault."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from preempt import config


def test_params_yaml_equals_composition_of_conf(project_root: Path) -> None:
    committed = yaml.safe_load((project_root / "params.yaml").read_text())
    assert committed == config.compose(config_dir=project_root / "conf"), (
        "params.yaml is stale: run `preempt compose_params` after editing conf/"
    )


def test_conf_has_no_hydra_or_env_interpolation(project_root: Path) -> None:
    for path in (project_root / "conf").rglob("*.yaml"):
        text = path.read_text()
        assert "${hydra:" not in text and "${oc.env" not in text, path


def test_load_params_errors_name_the_file(tmp_path: Path) -> None:
    with pytest.raises(config.ConfigError, match="not found"):
        config.load_params(tmp_path / "missing.yaml")
    bad = tmp_path / "bad.yaml"
    bad.write_text("- a list\n")
    with pytest.raises(config.ConfigError, match="mapping"):
        config.load_params(bad)


def test_section_names_missing_key() -> None:
    with pytest.raises(config.ConfigError, match=r"data\.window"):
        config.section({"data": {}}, "data", "window")
    assert config.section({"a": {"b": 3}}, "a", "b") == 3
