"""Cheap experiments: the paper's path runs without the ablation, zoo and simulator branches.

`make repro-paper` runs `dvc repro -s` over `preempt.paper_path.stages()`; `dvc exp run -S
train=ci detect` runs only the stages upstream of detect. Both are checked on DVC's own
graph and by a real dry run in a fresh copy (a fresh clone has no data: DVC's `--dry`
hashes missing dependencies and fails unless `-f` is given, DVC issue 9818).
"""

from __future__ import annotations

import subprocess
from pathlib import Path

import networkx as nx
import pytest
from dvc.dependency.param import ParamsDependency
from dvc.repo import Repo
from dvc.stage import PipelineStage
from pipeline_copy import copy_project, run_dvc

from preempt import config, paper_path
from preempt.paths import PROJECT_ROOT

pytestmark = pytest.mark.slow  # integration: `make paper-stages` and dry `dvc exp run`s in copies

CORE = ["fetch", "preprocess", "experiment_stats", "train", "detect", "makespan", "report"]


@pytest.fixture(scope="module")
def upstream() -> dict[str, set[str]]:
    return paper_path.upstream()


@pytest.fixture(scope="module")
def listed() -> list[str]:
    """What `make paper-stages` prints (what `make repro-paper` runs)."""
    out = subprocess.run(
        ["make", "-s", "paper-stages"], cwd=PROJECT_ROOT, capture_output=True, text=True, check=True
    ).stdout
    return out.split()


@pytest.fixture(scope="module")
def fresh(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return copy_project(tmp_path_factory.mktemp("fresh"))


def _ran(output: str) -> list[str]:
    return [line.split("'")[1] for line in output.splitlines() if line.startswith("Running stage")]


def test_paper_path_is_every_stage_without_a_branch_upstream(
    upstream: dict[str, set[str]], listed: list[str]
) -> None:
    assert listed == paper_path.stages()
    assert [s for s in listed if s in CORE] == CORE
    assert not [s for s in listed if paper_path.is_branch(s)]
    assert {"ablation", "zoo", "zoo_train@gru", "collect", "sim_closed_loop"} <= set(upstream)
    for name in set(listed) - paper_path.READS_BRANCHES:
        assert not [u for u in upstream[name] if paper_path.is_branch(u)], name
    figures = {s for s in upstream if s.startswith("fig")}
    left_out = figures - set(listed)
    assert left_out and all(any(paper_path.is_branch(u) for u in upstream[s]) for s in left_out)
    for i, name in enumerate(listed):  # `dvc repro -s` runs them in the order given
        assert not upstream[name] & set(listed[i + 1 :]), f"{name} listed before its inputs"


def test_stages_orders_inputs_first_on_a_small_graph(tmp_path: Path) -> None:
    (tmp_path / "dvc.yaml").write_text(
        "stages:\n"
        "  fig_b:\n    cmd: cp b.txt fb.txt\n    deps: [b.txt]\n    outs: [fb.txt]\n"
        "  b:\n    cmd: cp a.txt b.txt\n    deps: [a.txt]\n    outs: [b.txt]\n"
        "  a:\n    cmd: echo a > a.txt\n    outs: [a.txt]\n"
        "  zoo:\n    cmd: cp a.txt z.txt\n    deps: [a.txt]\n    outs: [z.txt]\n"
        "  fig_z:\n    cmd: cp z.txt fz.txt\n    deps: [z.txt]\n    outs: [fz.txt]\n"
        "  report:\n    cmd: cat b.txt z.txt > r.txt\n    deps: [b.txt, z.txt]\n"
        "    outs: [r.txt]\n"
    )
    subprocess.run(["git", "init", "-q"], cwd=tmp_path, check=True)
    run_dvc(tmp_path, "init", "-q")
    assert paper_path.stages(tmp_path) == ["a", "b", "fig_b", "report"]


@pytest.mark.slow  # 30-85 s here: DVC parses dvc.yaml and dvc.lock once per -s target
def test_dry_repro_of_the_paper_path_runs_no_branch(fresh: Path) -> None:
    done = run_dvc(fresh, "repro", "--dry", "-f", "-s", *paper_path.stages(fresh), timeout=300)
    assert done.returncode == 0, done.stdout + done.stderr
    ran = _ran(done.stdout)
    assert ran == paper_path.stages(fresh)
    assert not [name for name in ran if paper_path.is_branch(name)]


def test_dry_exp_run_to_detect_runs_only_its_upstream(fresh: Path) -> None:
    done = run_dvc(fresh, "exp", "run", "--dry", "-f", "-S", "train=ci", "detect", timeout=300)
    assert done.returncode == 0, done.stdout + done.stderr
    ran = _ran(done.stdout)
    assert sorted(ran) == sorted(CORE[:5]), done.stdout + done.stderr
    status = subprocess.run(
        ["git", "status", "--porcelain"], cwd=fresh, capture_output=True, text=True, check=True
    )
    assert status.stdout == "", status.stdout  # a dry experiment leaves the workspace as it was


def _stages_reading(changed: list[str]) -> set[str]:
    """Stages of dvc.yaml with a params dependency on one of the changed keys."""
    hit = set()
    for stage in Repo(str(PROJECT_ROOT)).index.stages:
        for dep in stage.deps:
            if isinstance(dep, ParamsDependency):
                keys = dep.params or [""]
                if any(c == k or c.startswith(k + ".") or not k for c in changed for k in keys):
                    hit.add(stage.name)
    return hit


def _leaves(params: dict, prefix: str = "") -> dict[str, object]:
    out: dict[str, object] = {}
    for key, value in params.items():
        name = f"{prefix}{key}"
        out.update(_leaves(value, name + ".") if isinstance(value, dict) else {name: value})
    return out


#: the branch stage that reads the train stage's fit: it copies it or fits its own, and
#: writes the zoo's fit either way (decision 0044), so nothing after it re-runs
TWIN = "zoo_train@paper_fcn"


def _reached_not_through(stage: str, start: set[str]) -> set[str]:
    """Stages downstream of `start` on some path that avoids `stage`."""
    graph = Repo(str(PROJECT_ROOT)).index.graph.copy()  # edges: reader -> what it reads
    stages = [n for n in graph.nodes if isinstance(n, PipelineStage)]
    graph.remove_nodes_from([n for n in stages if n.name == stage])
    return {
        n.name
        for n in stages
        if n.name != stage and {getattr(d, "name", None) for d in nx.descendants(graph, n)} & start
    }


@pytest.mark.parametrize("overrides", [["model=khanna_fcn", "train=ci"], ["model=gru"]])
def test_a_model_experiment_reruns_no_branch(
    overrides: list[str], upstream: dict[str, set[str]]
) -> None:
    """`dvc exp run -S model=... -S train=ci` re-runs train and what reads its outputs only:
    the zoo and the simulator have their own model and training (zoo.train,
    sim.closed_loop.model/.train), so their params do not change; the one branch stage that
    reads train's fit is zoo_train@paper_fcn, whose outputs do not follow it."""
    base, exp = _leaves(config.compose([])), _leaves(config.compose(overrides))
    changed = sorted(k for k in base.keys() | exp.keys() if base.get(k) != exp.get(k))
    assert changed and all(k.split(".")[0] in ("model", "train") for k in changed), changed
    direct = _stages_reading(changed)
    assert "train" in direct and TWIN not in direct
    assert "train" in upstream[TWIN]
    rerun = direct | _reached_not_through(TWIN, direct)
    assert {"detect", "makespan"} <= rerun
    assert not [s for s in rerun if paper_path.is_branch(s)], sorted(rerun)
    assert not {"fetch", "preprocess", "experiment_stats"} & rerun
