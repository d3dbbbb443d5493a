"""Main's dvc.lock is never stale: every stage's recorded code, params and command match.

A stage whose code or params changed since its results were recorded means committed
results that the committed code would not produce. Data the pipeline writes (the store,
models) is absent on a fresh clone: a missing dependency is not staleness, only a
modified one, a changed parameter or a changed command is. After changing a stage's
code or params: `dvc repro` and commit `dvc.lock` with the outputs.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from preempt.paths import PROJECT_ROOT

pytestmark = pytest.mark.slow  # integration: `dvc status` of the whole project

#: stages known to be stale on main, each with the reason and the fix; empty is the goal.
KNOWN_STALE: set[str] = set()


def stale_stages(status: dict) -> list[str]:
    """`stage (why)` for each stage of `dvc status --json` whose code, params or command changed."""
    out = []
    for stage, changes in status.items():
        for change in changes if isinstance(changes, list) else []:
            if change == "changed command":
                out.append(f"{stage} (command)")
            elif isinstance(change, dict):
                for path, what in (change.get("changed deps") or {}).items():
                    if what == "modified" or isinstance(what, dict):
                        out.append(f"{stage} ({path})")
    return sorted(out)


def test_the_committed_lock_matches_the_committed_code() -> None:
    dvc = Path(sys.executable).with_name("dvc")
    done = subprocess.run(
        [str(dvc), "status", "--json"],
        cwd=PROJECT_ROOT,
        capture_output=True,
        text=True,
        timeout=300,
        check=True,
    )
    stale = stale_stages(json.loads(done.stdout or "{}"))
    assert {entry.split(" ")[0] for entry in stale} == KNOWN_STALE, (
        "dvc.lock does not match the code: run `dvc repro` and commit it (and keep "
        f"KNOWN_STALE exact): {[e for e in stale if e.split(' ')[0] not in KNOWN_STALE]}"
    )


def test_staleness_is_read_from_dvc_status() -> None:
    status = {
        "detect": [{"changed deps": {"data/store": "deleted", "src/preempt/x.py": "modified"}}],
        "train": [{"changed deps": {"params.yaml": {"train.segment": 4096}}}],
        "report": ["changed command", {"changed outs": {"paper_figures/results.md": "deleted"}}],
        "fetch": [{"changed outs": {"data/raw": "deleted"}}],
    }
    assert stale_stages(status) == [
        "detect (src/preempt/x.py)",
        "report (command)",
        "train (params.yaml)",
    ]
