"""Where the notebooks get their data: the pipeline's outputs, or a synthetic stand-in.

The notebooks read `data/store` and `metrics/` when the pipeline has produced them, so
they show the real experiment; on a fresh checkout (or in the test suite, with
`PREEMPT_NOTEBOOK_SYNTHETIC=1`) they build a small synthetic store in a temporary
folder (`preempt.data.synthetic` + `preprocess`), so every cell still runs.
"""

from __future__ import annotations

import logging
import os
import tempfile
from pathlib import Path

from preempt.data.contact import ContactRule
from preempt.data.preprocess import Settings, build_store
from preempt.data.store import Store
from preempt.data.synthetic import FOLDERS, make_dataset
from preempt.paths import PROJECT_ROOT

log = logging.getLogger(__name__)
SYNTHETIC_ENV = "PREEMPT_NOTEBOOK_SYNTHETIC"
#: a synthetic experiment with episodes of 1-4 attempts per policy
SYNTHETIC_LABELS = {
    "training": (0, 1, 1, 0, 1, 0),
    "reactive": (0, 0, 1, 1, 0, 1, 0, 0, 0, 1, 0, 1),
    "preemptive": (0, 0, 1, 0, 1, 1, 0, 0, 1, 0, 1),
}


def use_synthetic() -> bool:
    return os.environ.get(SYNTHETIC_ENV, "") not in ("", "0")


def project_file(relative: str) -> Path | None:
    """A pipeline output under the project root, or None if absent (or synthetic forced)."""
    path = PROJECT_ROOT / relative
    return None if use_synthetic() or not path.exists() else path


def load_store(seed: int = 0) -> tuple[Store, str]:
    """(store, where it came from): `data/store` if present, else a synthetic one."""
    real = project_file("data/store")
    if real is not None:
        return Store.load(real), str(real)
    with tempfile.TemporaryDirectory(prefix="preempt-notebook-") as tmp:
        ds = make_dataset(Path(tmp), labels=SYNTHETIC_LABELS, seed=seed)
        store = build_store(ds.tree, Settings(experiments=dict(FOLDERS), contact=ContactRule()))
    log.info("no data/store: using a synthetic store (%d attempts)", store.n_attempts)
    return store, "synthetic (preempt.data.synthetic)"
