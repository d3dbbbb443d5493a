"""The paper's path: the DVC stages that need no ablation, zoo, cross-fit or simulator output.

DVC has no stage groups. `make repro-paper` runs `dvc repro -s` over this list, which runs
exactly these stages, in this order, each only if it changed: fetch, preprocess,
experiment_stats, train, detect, makespan, report and every stage (the paper's figures)
whose inputs come from those alone. `report` is on it although it reads the branches'
metrics: it reads the ones committed in git. Computed from dvc.yaml's graph, so a new
figure stage joins without a list to edit.

Example:
  python -m preempt.paper_path        # the stage names, one line
"""

from __future__ import annotations

import sys
from pathlib import Path

import networkx as nx
from dvc.repo import Repo
from dvc.stage import PipelineStage

from preempt.paths import PROJECT_ROOT

#: the expensive branches the paper's path leaves out, and the foreach stages that train
#: models beyond the paper's (`zoo_train@<model>`, `crossfit@<model>`)
BRANCHES = frozenset({"ablation", "zoo", "sim_calibration", "collect", "sim_closed_loop"})
BRANCH_PREFIXES = ("zoo_train@", "crossfit@")
#: on the path although branches are upstream: it reads their committed metrics
READS_BRANCHES = frozenset({"report"})


def is_branch(stage: str) -> bool:
    """Whether `stage` is one of the expensive branches."""
    return stage in BRANCHES or stage.startswith(BRANCH_PREFIXES)


def upstream(root: Path = PROJECT_ROOT) -> dict[str, set[str]]:
    """Each pipeline stage of dvc.yaml -> every stage it depends on, transitively."""
    graph = Repo(str(root)).index.graph  # edges point from a stage to the stages it reads
    return {
        s.name: {d.name for d in nx.descendants(graph, s) if isinstance(d, PipelineStage)}
        for s in graph.nodes
        if isinstance(s, PipelineStage)
    }


def stages(root: Path = PROJECT_ROOT) -> list[str]:
    """The paper's path, inputs before the stages that read them, else in dvc.yaml's order."""
    ups = upstream(root)
    position = {name: i for i, name in enumerate(ups)}  # dvc.yaml's order
    on_path = [
        name
        for name in ups
        if name in READS_BRANCHES
        or (not is_branch(name) and not any(is_branch(u) for u in ups[name]))
    ]
    graph = nx.DiGraph()
    graph.add_nodes_from(on_path)
    graph.add_edges_from((u, name) for name in on_path for u in ups[name] if u in on_path)
    return list(nx.lexicographical_topological_sort(graph, key=position.__getitem__))


if __name__ == "__main__":
    sys.stdout.write(" ".join(stages()) + "\n")
