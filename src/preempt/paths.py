"""Where the project keeps things.

Stages take their paths from the command line (so `dvc.yaml` is the one place that names
them); these are the defaults those commands fall back to, relative to the project root.
"""

from __future__ import annotations

from pathlib import Path

#: The repository root when installed editable (src/preempt/paths.py -> ../../).
PROJECT_ROOT = Path(__file__).resolve().parents[2]
CONF_DIR = PROJECT_ROOT / "conf"
PARAMS_FILE = Path("params.yaml")
RAW_DIR = Path("data/raw")
STORE_DIR = Path("data/store")
RESULTS_FRAGMENT_DIR = Path("metrics/results")
PAPER_FIGURES = Path("paper_figures")
