"""Every example of docs/formats.md and examples/ runs, and its output is what it says.

The commands are taken from the bash blocks of docs/formats.md (so the page cannot show a
command that does not work) and run through `preempt.cli.main` in a scratch folder that
holds `examples/` and `params.yaml`; the numbers each example prints are checked below.
"""

from __future__ import annotations

import json
import re
import shlex
import shutil
from pathlib import Path

import pytest
import yaml
from own_task_data import SESSIONS, scores_csv, scores_sessions_csv

from preempt.cli import main
from preempt.data.store import Store
from preempt.paths import PROJECT_ROOT

DOC = PROJECT_ROOT / "docs" / "formats.md"
EXAMPLES = PROJECT_ROOT / "examples"


def doc_commands() -> list[list[str]]:
    """The `preempt ...` commands of the page's bash blocks, continuation lines joined."""
    blocks = re.findall(r"```bash\n(.*?)```", DOC.read_text(), flags=re.S)
    text = "\n".join(blocks).replace("\\\n", " ")
    return [shlex.split(line)[1:] for line in text.splitlines() if line.startswith("preempt ")]


@pytest.fixture
def scratch(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    shutil.copytree(EXAMPLES, tmp_path / "examples")
    shutil.copy(PROJECT_ROOT / "params.yaml", tmp_path / "params.yaml")
    monkeypatch.chdir(tmp_path)
    return tmp_path


def test_the_page_shows_every_example() -> None:
    shown = " ".join(" ".join(c) for c in doc_commands())
    for path in ("examples/counts.yaml", "examples/retry_graph.yaml", "examples/scores.csv"):
        assert path in shown
    assert "examples/scores_sessions.csv" in shown
    assert "examples/attempts" in shown


@pytest.mark.parametrize("argv", doc_commands(), ids=lambda a: " ".join(a[:2]))
def test_every_documented_command_runs(argv: list[str], scratch: Path) -> None:
    if argv[:2] == ["makespan", "decide"] and argv[2] == "counts.yaml":
        assert main(["threshold", "examples/scores.csv", "--counts", "counts.yaml"]) == 0
    assert main(argv) == 0, argv


def test_scores_example_is_the_documented_synthetic_task() -> None:
    assert (EXAMPLES / "scores.csv").read_text() == scores_csv(60, seed=16)
    assert (EXAMPLES / "scores_sessions.csv").read_text() == scores_sessions_csv(25, seed=7)


def test_sessions_example_keeps_its_sessions_apart(scratch: Path, capsys) -> None:
    """Three sessions, each judged by a rule chosen on the other two; the classifier
    drifts on the later ones, so the first session's out-of-fold makespan is the lowest."""
    assert main(["threshold", "examples/scores_sessions.csv", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    per = out["per_session"]
    assert [r["session"] for r in per] == [name for name, *_ in SESSIONS]
    assert [r["attempts"] for r in per] == [25, 25, 25]
    assert out["cross_validation"] == "leave-one-session-out CV over 3 sessions"
    assert per[0]["makespan_s"] == out["between_sessions_s"]["min"]
    assert main(["threshold", "examples/scores.csv", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["per_session"] is None


def test_counts_example_is_the_rates_example(scratch: Path, capsys) -> None:
    """The counts file holds the rates of the calculator's example (100 attempts)."""
    assert main(["makespan", "observed", "examples/counts.yaml", "--json"]) == 0
    observed = json.loads(capsys.readouterr().out)
    rates = ["--p-success", "0.6", "--catch-rate", "0.85", "--false-abort-rate", "0.10"]
    argv = ["makespan", "preemptive", *rates, "--undecided-rate", "0.05"]
    assert main([*argv, "--mts", "20", "--mtf", "45", "--mtn", "8", "--json"]) == 0
    stated = json.loads(capsys.readouterr().out)
    assert observed["derived_s"] == pytest.approx(stated["derived_s"])
    assert observed["derived_s"] == pytest.approx(17.7 / 0.54)


def test_retry_graph_example(scratch: Path, capsys) -> None:
    assert main(["makespan", "graph", "examples/retry_graph.yaml", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    ends = 0.9 * 0.7 + 0.9 * 0.02  # an attempt ends the episode: Done or Broken
    assert out["absorption"]["Broken"] == pytest.approx(0.9 * 0.02 / ends)
    assert out["time_to_absorption_discrete_s"] == pytest.approx((1 + 6 + 0.9 * 14) / ends)
    assert out["time_to_absorption_continuous_s"] == pytest.approx((6 + 0.9 * 14) / ends)


def test_attempt_examples_validate_and_preprocess(scratch: Path, caplog) -> None:
    assert main(["validate", "examples/attempts"]) == 0
    store = scratch / "store"
    roles = ["--experiment", "training=my-training", "--experiment", "reactive=my-reactive"]
    argv = ["preprocess", "--raw", "examples/attempts", "--params", "params.yaml"]
    assert main([*argv, "--out", str(store), *roles]) == 0
    attempts = Store.load(store).attempts
    assert attempts.groupby("experiment")["success"].agg(list).to_dict() == {
        "reactive": [False, True],
        "training": [True, False],
    }
    assert set(attempts["format"]) == {"reactive", "preemptive"}


def test_threshold_counts_file_is_a_counts_file(scratch: Path) -> None:
    assert main(["threshold", "examples/scores.csv", "--counts", "c.yaml"]) == 0
    written = yaml.safe_load((scratch / "c.yaml").read_text())
    assert set(written) == {"counts", "times"}
    assert sum(written["counts"].values()) == 60
