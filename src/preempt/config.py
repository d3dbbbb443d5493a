"""One loader for the composed parameters.

`conf/` is the single source of configuration; `params.yaml` is its composition (DVC's
Hydra integration rewrites it on `dvc exp run -S ...`). Every stage reads `params.yaml`
through `load_params`, and Hydra apps for multirun receive the same tree from Hydra, so a
stage and a sweep job see identical parameters.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import yaml
from hydra import compose as hydra_compose
from hydra import initialize_config_dir
from hydra.errors import HydraException
from omegaconf import OmegaConf
from omegaconf.errors import OmegaConfBaseException

from preempt import schema
from preempt.paths import CONF_DIR, PARAMS_FILE
from preempt.schema import ConfigError

__all__ = ["ConfigError", "compose", "dump_params", "load_params", "section"]


def load_params(path: str | Path = PARAMS_FILE) -> dict[str, Any]:
    """Read the composed parameters (`params.yaml`) with `yaml.safe_load`; check the schema."""
    path = Path(path)
    if not path.exists():
        raise ConfigError(
            f"{path}: parameter file not found; run from the project root, or regenerate it "
            "with `preempt compose_params`"
        )
    try:
        params = yaml.safe_load(path.read_text())
    except yaml.YAMLError as err:
        raise ConfigError(f"{path}: not valid YAML: {err}") from err
    if not isinstance(params, dict):
        raise ConfigError(f"{path}: expected a mapping at the top level")
    return schema.validate(params, str(path))


def section(params: dict[str, Any], *keys: str) -> Any:
    """`params[k1][k2]...`, with an error naming the missing key path."""
    node: Any = params
    for depth, key in enumerate(keys):
        if not isinstance(node, dict) or key not in node:
            dotted = ".".join(keys[: depth + 1])
            raise ConfigError(f"params: missing key '{dotted}' (add it to conf/)")
        node = node[key]
    return node


def compose(overrides: Sequence[str] = (), config_dir: Path = CONF_DIR) -> dict[str, Any]:
    """Compose `conf/config.yaml` with Hydra, exactly as `dvc exp run` does; check the schema."""
    source = f"{config_dir}" + (f" with {' '.join(overrides)}" if overrides else "")
    try:
        with initialize_config_dir(config_dir=str(config_dir.resolve()), version_base=None):
            cfg = hydra_compose(config_name="config", overrides=list(overrides))
        params = OmegaConf.to_container(cfg, resolve=True)
    except (HydraException, OmegaConfBaseException) as err:
        raise ConfigError(f"{source}: {str(err).splitlines()[0]}") from err
    return schema.validate(params, source)  # type: ignore[arg-type]


def dump_params(params: dict[str, Any]) -> str:
    """Serialise parameters the way they are committed (stable key order)."""
    return yaml.safe_dump(params, sort_keys=False, default_flow_style=False)
