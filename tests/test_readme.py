"""The README's three paths work as written: their bash blocks run, verbatim, in a copy.

Each path's block runs in bash in a throw-away copy of the project (a fresh git
repository, no DVC cache: a newcomer's clone), laid out as the project is here, with
`../shared/datasets` beside it where the dataset mirror is, and a `.venv` whose `bin`
and `share` are this environment's. Reading the results and using it on your own task
take seconds; the cheap experiment trains (CI size, minutes), so it is `slow`. After it,
`dvc exp show --only-changed` must show detect's Eq. 1 (`detect_eq1_s`) of the new
detector beside the committed one, and its undo must leave `git status` empty.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest
from pipeline_copy import copy_project

from preempt.paths import PROJECT_ROOT

README = PROJECT_ROOT / "README.md"
PATHS = {
    "results": "## 1. Read the results",
    "experiment": "## 2. Run one cheap experiment",
    "own_task": "## 3. Use it on your own task",
}
MAX_LINES = 120
#: the DVC metrics file of stage detect, where the cheap experiment ends
DETECT_HEADLINE = "metrics/detect_headline.json"


def block(heading: str) -> list[str]:
    """The command lines of the first bash block under `heading` (continuations joined)."""
    text = README.read_text()
    start = text.index(heading)
    found = re.search(r"```bash\n(.*?)```", text[start:], flags=re.S)
    assert found is not None, f"README: no bash block under {heading!r}"
    return [line for line in found.group(1).replace("\\\n", " ").splitlines() if line.strip()]


def newcomer_clone(base: Path, mirror: Path | None) -> Path:
    """A copy of the project at `base/main`, the mirror at `base/shared/datasets`."""
    repo = copy_project(base / "main")
    if mirror is not None:
        (base / "shared").mkdir()
        (base / "shared" / "datasets").symlink_to(mirror)
    venv = repo / ".venv"  # a real folder (git ignores it), with this environment inside
    venv.mkdir()
    for part in ("bin", "share"):
        (venv / part).symlink_to(Path(sys.executable).parent.parent / part)
    return repo


def bash(repo: Path, script: str, timeout: float = 300) -> subprocess.CompletedProcess[str]:
    """`script` in bash -e in `repo`, with PATH as a new shell has it (no venv on it)."""
    env = {k: v for k, v in os.environ.items() if k not in ("VIRTUAL_ENV", "PREEMPT_DATA_MIRROR")}
    bindir = str(Path(sys.executable).parent)
    env["PATH"] = os.pathsep.join(p for p in env["PATH"].split(os.pathsep) if p != bindir)
    return subprocess.run(
        ["bash", "-euo", "pipefail", "-c", script],
        cwd=repo,
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def test_the_readme_is_a_short_front_door() -> None:
    lines = README.read_text().splitlines()
    assert len(lines) < MAX_LINES, f"README.md: {len(lines)} lines (at most {MAX_LINES - 1})"
    headings = [line for line in lines if line.startswith("## ")]
    assert headings[0] == "## Two commands"
    assert [h for h in headings if h[3].isdigit()] == [
        next(h for h in headings if h.startswith(p)) for p in PATHS.values()
    ]
    for heading in PATHS.values():
        assert block(heading), heading


def test_every_local_link_of_the_readme_exists() -> None:
    links = re.findall(r"\]\(([^)#]+)(?:#[^)]*)?\)", README.read_text())
    missing = [link for link in links if not (PROJECT_ROOT / link).exists()]
    assert links and missing == []


@pytest.fixture(scope="module")
def clone(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return newcomer_clone(tmp_path_factory.mktemp("newcomer"), mirror=None)


def test_reading_the_results(clone: Path) -> None:
    template = clone / ".venv/share/preempt/dvc_plots.html"  # what .dvc/config names
    assert template.is_file(), f"{template.resolve()} missing: run make install"
    done = bash(clone, "\n".join(block(PATHS["results"])))
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    headline = json.loads((clone / "paper_figures/headline.json").read_text())
    assert str(headline["reactive_s"]) in done.stdout  # dvc metrics show
    page = (clone / "dvc_plots/index.html").read_text()  # dvc plots show, the offline page
    assert "vegaEmbed(" in page and "cdn.jsdelivr" not in page


def test_using_it_on_your_own_task(clone: Path) -> None:
    done = bash(clone, "\n".join(block(PATHS["own_task"])))
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    assert (clone / "counts.yaml").is_file()  # threshold wrote the counts decide read
    assert (clone / "my_store").is_dir()  # preprocess of the example folders


def _metrics(shown: list[dict[str, Any]]) -> tuple[dict[str, Any], dict[str, dict[str, Any]]]:
    """(the baseline's metrics, each named experiment's) from `dvc exp show --json`."""

    def flat(rev: dict[str, Any]) -> dict[str, Any]:
        files = (rev.get("data") or {}).get("metrics") or {}
        return {
            f"{path}:{key}": value
            for path, content in files.items()
            for key, value in (content.get("data") or {}).items()
        }

    baseline = next(c for c in shown if c.get("rev") != "workspace")
    exps = {
        rev.get("name"): flat(rev)
        for exp in baseline.get("experiments") or []
        for rev in exp.get("revs") or []
    }
    return flat(baseline), exps


@pytest.mark.slow
@pytest.mark.realdata
def test_the_cheap_experiment_shows_its_number_and_undoes(tmp_path: Path, mirror: Path) -> None:
    repo = newcomer_clone(tmp_path, mirror)
    lines = block(PATHS["experiment"])
    prelude = [line for line in lines if line.startswith(("source ", "export "))]
    steps = [line for line in lines if line not in prelude]
    name = re.search(r"--name (\S+)", steps[0]).group(1)  # type: ignore[union-attr]
    out: dict[str, str] = {}
    for step in steps:
        done = bash(repo, "\n".join([*prelude, step]), timeout=1500)
        assert done.returncode == 0, f"{step}\n{done.stdout[-3000:]}{done.stderr[-3000:]}"
        out[step.split("#")[0].strip()] = done.stdout
        if step.startswith("dvc exp run"):
            shown = bash(repo, "\n".join([*prelude, "dvc exp show --json"]))
            baseline, exps = _metrics(json.loads(shown.stdout))
            changed = [k for k, v in exps[name].items() if baseline.get(k) != v]
            assert changed, f"{name}: no metric differs from the baseline {baseline}"
    # detect's own headline: Eq. 1 at the new detector's operating point, beside the
    # committed one (absent from a baseline whose detect predates the file), 5 digits
    eq1 = f"{DETECT_HEADLINE}:detect_eq1_s"
    assert eq1 in changed, (changed, baseline)
    only_changed = out["dvc exp show --only-changed"]
    assert name in only_changed and "detect_eq1_s" in only_changed, only_changed
    assert f"{exps[name][eq1]:.5g}" in only_changed, only_changed
    assert "detect_eq1_s" in out[f"dvc exp diff HEAD {name}"]
    assert out["git status --short"] == ""  # the undo left nothing behind
    shown = bash(repo, "\n".join([*prelude, "dvc exp show --json"]))
    assert name not in _metrics(json.loads(shown.stdout))[1]
    assert bash(repo, "git status --porcelain").stdout == ""
