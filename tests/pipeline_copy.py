"""A throw-away copy of the project in which `dvc repro` can run without touching ours.

The copy holds what git would (tracked and untracked-but-not-ignored files), in a fresh
git repository, so DVC behaves as on a fresh clone, uncommitted work included.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

from preempt.paths import PROJECT_ROOT


def copy_project(dest: Path) -> Path:
    """Copy the project's files into `dest` and make it a git repository with one commit."""
    listed = (
        subprocess.run(
            ["git", "ls-files", "--cached", "--others", "--exclude-standard", "-z"],
            cwd=PROJECT_ROOT,
            check=True,
            capture_output=True,
        )
        .stdout.decode()
        .split("\0")
    )
    for rel in filter(None, listed):
        src = PROJECT_ROOT / rel
        if src.is_file():
            (dest / rel).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dest / rel)
    git = ["git", "-c", "user.name=test", "-c", "user.email=test@example.invalid"]
    subprocess.run([*git, "init", "-q"], cwd=dest, check=True)
    subprocess.run([*git, "add", "-A"], cwd=dest, check=True)
    subprocess.run([*git, "commit", "-qm", "copy"], cwd=dest, check=True)
    return dest


def run_dvc(repo: Path, *args: str, env: dict[str, str] | None = None, timeout: float = 900):
    """Run `dvc ARGS` in `repo` with the project's environment on PATH; return the result."""
    bindir = str(Path(sys.executable).parent)
    full_env = os.environ | {"PATH": bindir + os.pathsep + os.environ.get("PATH", "")}
    full_env |= env or {}
    return subprocess.run(
        [str(Path(bindir) / "dvc"), *args],
        cwd=repo,
        env=full_env,
        capture_output=True,
        text=True,
        timeout=timeout,
    )
