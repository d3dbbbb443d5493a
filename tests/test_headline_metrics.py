"""Experiments that show their result: the stages a targeted experiment ends at (`detect`,
`makespan`) declare small DVC metrics files of their own headline numbers (issue 26).

After `dvc exp run -S train=ci detect`, `dvc exp show` and `dvc metrics diff` must list the
new Eq. 1 beside the baseline's; the keys are short and unique across the metrics files,
so `dvc exp show --only-changed` names them without their file's path and stays narrow.
That is checked on a tiny DVC project with the same metrics declarations (the project's
own `detect` needs a trained model), whose stages write their headlines with the stages'
own `headline` functions.
"""

from __future__ import annotations

import json
import shlex
import subprocess
import textwrap
from pathlib import Path
from typing import Any

import pytest
import yaml
from pipeline_copy import run_dvc

from preempt.paths import PROJECT_ROOT
from preempt.report.rows import HEADLINE
from preempt.stages import detect, makespan

#: stage -> its headline, as dvc.yaml declares it
HEADLINES = {
    "detect": "metrics/detect_headline.json",
    "makespan": "metrics/makespan_headline.json",
    "report": "paper_figures/headline.json",
}


def _stages() -> dict[str, Any]:
    return yaml.safe_load((PROJECT_ROOT / "dvc.yaml").read_text())["stages"]


@pytest.mark.parametrize("stage", ["detect", "makespan"])
def test_each_stage_declares_the_headline_it_writes(stage: str) -> None:
    body = _stages()[stage]
    assert body["metrics"] == [{HEADLINES[stage]: {"cache": False}}]
    words = shlex.split(body["cmd"])
    assert words[words.index("--headline") + 1] == HEADLINES[stage]


def test_the_headline_keys_are_unique_across_the_metrics_files() -> None:
    keys = [
        *detect.headline({"eq1": {"derived_step1_s": 1.0, "error_pct": 2.0}}),
        *makespan.headline({"reactive": {"derived_s": 3.0}, "preemptive": {"derived_s": 2.0},
                            "saved_s": 1.0}),
        *HEADLINE,
    ]  # fmt: skip
    assert len(keys) == len(set(keys)) == 11
    assert max(map(len, keys)) <= 14


def test_the_headlines_of_the_committed_metrics() -> None:
    """The headlines hold the numbers of the full metrics, under their short keys."""
    numbers = json.loads((PROJECT_ROOT / "metrics/makespan.json").read_text())
    assert makespan.headline(numbers) == {
        "model_eq9_s": numbers["reactive"]["derived_s"],
        "model_eq1_s": numbers["preemptive"]["derived_s"],
        "model_saved_s": numbers["saved_s"],
    }
    eq1 = json.loads((PROJECT_ROOT / "metrics/detect.json").read_text())["eq1"]
    assert detect.headline({"eq1": eq1}) == {
        "detect_eq1_s": eq1["derived_step1_s"],
        "detect_err_pct": eq1["error_pct"],
    }


#: the tiny project's stages: each writes its headline with the stage's own function
WRITER = textwrap.dedent(
    """
    import json, sys
    import yaml
    from preempt.stages import detect, makespan
    epochs = yaml.safe_load(open("params.yaml"))["train"]["epochs"]
    stage, path = sys.argv[1], sys.argv[2]
    if stage == "detect":
        eq1 = {"derived_step1_s": 70.0 + epochs / 8, "error_pct": -12.0 + epochs / 4}
        numbers = detect.headline({"eq1": eq1})
    elif stage == "makespan":
        numbers = makespan.headline(
            {"reactive": {"derived_s": 103.6}, "preemptive": {"derived_s": 74.4}, "saved_s": 29.2}
        )
    else:
        numbers = json.load(open("headline_committed.json"))
    json.dump(numbers, open(path, "w"))
    """
)


def _tiny_project(root: Path) -> Path:
    """A git + DVC project: params train.epochs; detect -> makespan, and report."""
    stages = {}
    for stage, path in HEADLINES.items():
        upstream = [HEADLINES["detect"]] if stage == "makespan" else []
        stages[stage] = {
            "cmd": f"python write.py {stage} {path}",
            "deps": ["write.py", *upstream],
            "params": ["train"] if stage == "detect" else [],
            "metrics": [{path: {"cache": False}}],
        }
    (root / "metrics").mkdir(parents=True)
    (root / "paper_figures").mkdir()
    (root / "dvc.yaml").write_text(yaml.safe_dump({"stages": stages}, sort_keys=False))
    (root / "params.yaml").write_text("train:\n  name: paper\n  epochs: 10\n")
    (root / "write.py").write_text(WRITER)
    (root / "headline_committed.json").write_text(
        (PROJECT_ROOT / "paper_figures/headline.json").read_text()
    )
    git = ["git", "-c", "user.name=test", "-c", "user.email=test@example.invalid"]
    subprocess.run([*git, "init", "-q"], cwd=root, check=True)
    _ok(run_dvc(root, "init", "-q"))
    _ok(run_dvc(root, "repro", "-q"))
    subprocess.run([*git, "add", "-A"], cwd=root, check=True)
    subprocess.run([*git, "commit", "-qm", "baseline"], cwd=root, check=True)
    return root


def _ok(done: subprocess.CompletedProcess[str]) -> str:
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    return done.stdout


@pytest.mark.slow
def test_an_experiment_shows_its_eq1_beside_the_baseline(tmp_path: Path) -> None:
    repo = _tiny_project(tmp_path / "tiny")
    _ok(run_dvc(repo, "exp", "run", "-q", "-S", "train.epochs=2", "detect"))
    wide = {"COLUMNS": "400"}  # DVC fits the table to the terminal; measure what it needs
    shown = _ok(run_dvc(repo, "exp", "show", "--only-changed", "--no-pager", env=wide))
    lines = [line.rstrip() for line in shown.splitlines() if line.strip()]
    header = next(line for line in lines if "Experiment" in line).split()
    assert {"detect_eq1_s", "detect_err_pct", "train.epochs"} <= set(header), header
    assert not any(":" in word for word in header), header  # no column needs its file's path
    assert max(len(line) for line in lines) <= 100, shown
    assert "71.25" in shown and "70.25" in shown  # Eq. 1 of the baseline and of the experiment
    diff = _ok(run_dvc(repo, "metrics", "diff", "--md"))
    assert "detect_eq1_s" in diff and "detect_err_pct" in diff
