"""Parameters for a command run on a user's own files: `--params FILE`, or without it the
package's defaults, so that no `params.yaml` of this repository is needed.

The defaults are conf/ composed as `preempt compose_params` (and DVC) compose it, not the
working tree's `params.yaml`, which an experiment may have rewritten. The DVC stages
always pass `--params`.
"""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Any

from preempt import config
from preempt.config import ConfigError
from preempt.paths import CONF_DIR

log = logging.getLogger(__name__)

#: the --help text of an optional --params
PARAMS_HELP = "params.yaml (default: the package's defaults, conf/ composed)"


def params_or_defaults(path: Path | None) -> dict[str, Any]:
    """The parameters of `path`, or the package's defaults where it is None."""
    if path is not None:
        return config.load_params(path)
    if not (CONF_DIR / "config.yaml").is_file():
        raise ConfigError(
            f"no --params given and the package's defaults ({CONF_DIR}) are not installed: "
            "give --params params.yaml (`preempt compose_params` writes one)"
        )
    log.info("no --params: the package's defaults (%s, composed)", CONF_DIR)
    return config.compose()
