"""`repro_noop_s`: a `dvc repro` with every stage up to date (goal <= 5 s); `dvc_status_s`.

What a user pays to learn that nothing needs to run. Measured in the project itself, only
when `dvc status` says everything is up to date (otherwise `dvc repro` would run real
stages, the full training among them). When a stage is stale (a fresh clone without a
filled DVC cache, or code edited since the last run) only `dvc_status_s` (what learning
that costs) is written, and its `note` says why `repro_noop_s` is missing. A busy
project (another `dvc` command holds its lock) is an error, not a skip.
"""

from __future__ import annotations

import json
import logging
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from benchmarks.common import entry
from preempt.errors import UserError
from preempt.paths import PROJECT_ROOT

log = logging.getLogger(__name__)
DVC = str(Path(sys.executable).parent / "dvc")


def timed_dvc(root: Path, *args: str) -> tuple[float, subprocess.CompletedProcess[str]]:
    t0 = time.perf_counter()
    done = subprocess.run([DVC, *args], cwd=root, capture_output=True, text=True)
    if done.returncode != 0:
        why = (done.stderr.strip().splitlines() or ["(no message)"])[0]
        raise UserError(f"bench_pipeline: `dvc {' '.join(args)}` failed in {root}: {why}")
    return time.perf_counter() - t0, done


def measure(root: Path, repeat: int = 3) -> list[dict[str, Any]]:
    """`repro_noop_s` and `dvc_status_s` of the DVC project at `root`, or `dvc_status_s`
    alone (with the reason) when some stage is not up to date."""
    status_s, status = timed_dvc(root, "status", "--json")
    stale = sorted(json.loads(status.stdout or "{}"))
    if stale:
        note = (
            f"repro_noop_s not measured: {len(stale)} stages not up to date (e.g. {stale[0]}); "
            "`dvc pull` (a fresh clone) or `make repro` first"
        )
        log.warning("bench_pipeline: %s", note)
        return [entry("dvc_status_s", status_s, "s", note=note)]
    best = min(timed_dvc(root, "repro")[0] for _ in range(repeat))
    # baseline: `dvc status`, the least a no-op can cost (it reads the same lock and hashes)
    return [
        entry("repro_noop_s", best, "s", baseline=status_s, ratio=status_s / best),
        entry("dvc_status_s", status_s, "s"),
    ]


def _toy_project(root: Path) -> None:
    """A one-stage DVC project at `root`, reproduced once, so both paths can be timed."""
    (root / "dvc.yaml").write_text(
        "stages:\n  hello:\n    cmd: echo hello > out.txt\n    outs: [out.txt]\n"
    )
    timed_dvc(root, "init", "--no-scm", "--quiet")
    timed_dvc(root, "repro", "--quiet")


def run(tiny: bool = False) -> list[dict[str, Any]]:
    if not tiny:
        return measure(PROJECT_ROOT)
    with tempfile.TemporaryDirectory(prefix="bench-pipeline-") as tmp:
        root = Path(tmp)
        _toy_project(root)
        return measure(root, repeat=1)
