"""`repro_noop_s`: a `dvc repro` with every stage up to date (goal <= 5 s).

What a user pays to learn that nothing needs to run. Measured in the project itself, only
when `dvc status` says everything is up to date (otherwise `dvc repro` would run real
stages, the full training among them); run `make repro` first.
"""

from __future__ import annotations

import logging
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

from benchmarks.common import entry
from preempt.paths import PROJECT_ROOT

log = logging.getLogger(__name__)
DVC = str(Path(sys.executable).parent / "dvc")


def _timed(*args: str) -> tuple[float, subprocess.CompletedProcess[str]]:
    t0 = time.perf_counter()
    done = subprocess.run([DVC, *args], cwd=PROJECT_ROOT, capture_output=True, text=True)
    return time.perf_counter() - t0, done


def run() -> list[dict[str, Any]]:
    status_s, status = _timed("status", "--quiet")
    if status.returncode != 0:
        log.warning("pipeline not up to date (dvc status); run `make repro` first: skipped")
        return []
    best = min(_timed("repro")[0] for _ in range(3))
    # baseline: `dvc status`, the least a no-op can cost (it reads the same lock and hashes)
    return [entry("repro_noop_s", best, "s", baseline=status_s, ratio=status_s / best)]
