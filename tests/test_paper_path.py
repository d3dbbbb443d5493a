"""Cheap experiments: the paper's path runs without the ablation, zoo and simulator branches.

`make repro-paper` runs `dvc repro -s` over the Makefile's PAPER_STAGES; `dvc exp run -S
train=ci detect` runs only the stages upstream of detect. Both are checked on DVC's own
graph and by a real dry run in a fresh copy (a fresh clone has no data: DVC's `--dry`
hashes missing dependencies and fails unless `-f` is given, DVC issue 9818).
"""

from __future__ import annotations

import subprocess
from pathlib import Path

import networkx as nx
import pytest
from dvc.repo import Repo
from pipeline_copy import copy_project, run_dvc

from preempt.paths import PROJECT_ROOT

#: the expensive branches the paper's path leaves out (zoo_train@* by prefix)
BRANCHES = ("ablation", "zoo", "zoo_train@", "sim_calibration", "collect", "sim_closed_loop")
#: reads the branches' committed metrics, so it is on the path although they are upstream
READS_BRANCHES = {"report"}


def _is_branch(name: str) -> bool:
    return any(name == b or (b.endswith("@") and name.startswith(b)) for b in BRANCHES)


def _paper_stages() -> list[str]:
    out = subprocess.run(
        ["make", "-s", "paper-stages"], cwd=PROJECT_ROOT, capture_output=True, text=True, check=True
    ).stdout
    return out.split()


@pytest.fixture(scope="module")
def upstream() -> dict[str, set[str]]:
    """Each stage of dvc.yaml -> the stages it depends on, transitively (DVC's graph)."""
    graph = Repo(str(PROJECT_ROOT)).index.graph  # edges point from a stage to its deps
    return {
        s.addressing: {d.addressing for d in nx.descendants(graph, s)}
        for s in graph.nodes
        if not s.addressing.endswith(".dvc")
    }


@pytest.fixture(scope="module")
def fresh(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return copy_project(tmp_path_factory.mktemp("fresh"))


def _ran(output: str) -> list[str]:
    return [line.split("'")[1] for line in output.splitlines() if line.startswith("Running stage")]


def test_paper_stages_are_the_stages_without_a_branch_upstream(
    upstream: dict[str, set[str]],
) -> None:
    listed = _paper_stages()
    assert len(listed) == len(set(listed)) and set(listed) <= set(upstream)
    without_branch = {
        name
        for name, ups in upstream.items()
        if not _is_branch(name) and not any(_is_branch(u) for u in ups)
    }
    assert set(listed) - READS_BRANCHES == without_branch, (
        "Makefile PAPER_STAGES must list every stage that needs no ablation/zoo/simulator output"
    )
    for i, name in enumerate(listed):  # `dvc repro -s` runs them in the order given
        assert not upstream[name] & set(listed[i + 1 :]), f"{name} listed before its inputs"


def test_dry_repro_of_the_paper_path_runs_no_branch(fresh: Path) -> None:
    done = run_dvc(fresh, "repro", "--dry", "-f", "-s", *_paper_stages(), timeout=300)
    assert done.returncode == 0, done.stdout + done.stderr
    ran = _ran(done.stdout)
    assert ran == _paper_stages()
    assert not [name for name in ran if _is_branch(name)]


def test_dry_exp_run_to_detect_runs_only_its_upstream(fresh: Path) -> None:
    done = run_dvc(fresh, "exp", "run", "--dry", "-f", "-S", "train=ci", "detect", timeout=300)
    assert done.returncode == 0, done.stdout + done.stderr
    assert sorted(_ran(done.stdout)) == sorted(
        ["fetch", "preprocess", "experiment_stats", "train", "detect"]
    )
    status = subprocess.run(
        ["git", "status", "--porcelain"], cwd=fresh, capture_output=True, text=True, check=True
    )
    assert status.stdout == ""  # a dry experiment leaves the workspace as it was
