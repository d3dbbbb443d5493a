"""Where the project keeps things.

Stages take every path from the command line (so `dvc.yaml` is the one place that names
them); what is left here is the project's own layout, relative to the project root, and
the defaults of the commands not yet moved to `preempt.stages`.
"""

from __future__ import annotations

from pathlib import Path

#: The repository root when installed editable (src/preempt/paths.py -> ../../).
PROJECT_ROOT = Path(__file__).resolve().parents[2]
CONF_DIR = PROJECT_ROOT / "conf"
PARAMS_FILE = Path("params.yaml")
STORE_DIR = Path("data/store")
RESULTS_FRAGMENT_DIR = Path("metrics/results")
