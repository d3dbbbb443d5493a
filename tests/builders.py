"""Builders shared by the whole suite (one module; test folders do not import each other)."""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any

import yaml

from preempt.paths import PROJECT_ROOT


def project_params() -> dict[str, Any]:
    """A fresh copy of the committed composition, params.yaml."""
    return yaml.safe_load((PROJECT_ROOT / "params.yaml").read_text())


def merged(base: dict[str, Any], changes: dict[str, Any]) -> dict[str, Any]:
    """`base` with `changes` merged in, nested mappings key by key (neither is modified)."""
    out = copy.deepcopy(base)
    for key, value in changes.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = merged(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out


def params_file(directory: Path, changes: dict[str, Any]) -> Path:
    """Write the project's params with `changes` merged in to DIRECTORY/params.yaml."""
    path = directory / "params.yaml"
    path.write_text(yaml.safe_dump(merged(project_params(), changes), sort_keys=False))
    return path
