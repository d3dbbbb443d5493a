"""A user's mistake is one line and exit status 2, never a traceback: over the CLI.

For each free command that reads a user's file or rate: a missing file, bad YAML, an
unknown key and an out-of-range rate. And one --help style: every free command's help
ends its description with an example and never prints "(default: None)".
"""

from __future__ import annotations

import logging
from pathlib import Path

import pytest

from preempt.cli import main

RATES = ["--p-success", "0.6", "--catch-rate", "0.85", "--false-abort-rate", "0.1"]
TASK = ["--mts", "20", "--mtf", "45", "--mtn", "8"]
COUNTS = (
    "counts: {tp: 5, fn: 1, tn: 4, fp: 1, ncs: 1, ncf: 1}\n"
    "times: {mts_s: 20, mtf_s: 45, mtn_s: 8}\n"
)
HEADER = "attempt,time_s,score,outcome"
GRAPH = (
    "states: [{name: Run}, {name: T, dwell_s: 3}, {name: Done, absorbing: true}]\n"
    "edges: [{src: Run, dst: T, prob: 1, kind: success}, {src: T, dst: Done, prob: 1, %s}]\n"
)
FREE = ("makespan", "threshold", "preprocess", "detect", "experiment_stats", "fetch", "validate")


def _code(argv: list[str]) -> int:
    """The exit status of `preempt argv` (argparse's own errors exit through SystemExit)."""
    try:
        return main(argv)
    except SystemExit as exc:
        return int(exc.code or 0)


OBSERVED, GRAPH_CMD = ["makespan", "observed", "{d}/f.yaml"], ["makespan", "graph", "{d}/f.yaml"]
PRE, BE = ["makespan", "preemptive"], ["makespan", "breakeven"]
PREPROCESS = ["preprocess", "--raw", "{d}", "--params", "params.yaml", "--out", "{d}/s"]
CASES = {
    "observed: missing file": (["makespan", "observed", "{d}/none.yaml"], None, "none.yaml"),
    "decide: bad YAML": (["makespan", "decide", "{d}/f.yaml"], "counts: [1,\n", "f.yaml"),
    "observed: unknown key": (OBSERVED, COUNTS + "extra: 1\n", "extra"),
    "observed: missing count": (OBSERVED, COUNTS.replace("ncf: 1", "ncf_: 1"), "ncf"),
    "graph: unknown edge key": (GRAPH_CMD, GRAPH % "label: x", "label"),
    "graph: no kind": (GRAPH_CMD, GRAPH.replace(", %s}", "}"), "'kind'] missing"),
    "threshold: missing file": (["threshold", "{d}/none.csv"], None, "no such file"),
    "threshold: unknown column": (["threshold", "{d}/f.yaml"], HEADER + ",x\n", "['x'] unknown"),
    "preemptive: rate out of range": ([*PRE, *RATES[:3], "1.5", *RATES[4:], *TASK], None, "1.5"),
    "preemptive: rates above 1": ([*PRE, *RATES, "--undecided-rate", ".2", *TASK], None, "most 1"),
    "preemptive: both forms": ([*PRE, *RATES, "--p-tp", "0.3", *TASK], None, "not both"),
    "breakeven: rate out of range": ([*BE, *RATES[:5], "-0.1", *TASK], None, "-0.1"),
    "preprocess: unknown role": ([*PREPROCESS, "--experiment", "x=y"], None, "x=y"),
}


@pytest.mark.parametrize("case", list(CASES))
def test_one_line_no_traceback(case: str, tmp_path: Path, capsys, caplog) -> None:
    argv, content, named = CASES[case]
    if content is not None:
        (tmp_path / "f.yaml").write_text(content)
    caplog.set_level(logging.ERROR)
    assert _code([a.replace("{d}", str(tmp_path)) for a in argv]) == 2
    err = capsys.readouterr().err + caplog.text
    assert "Traceback" not in err
    assert named in err, err
    errors = [r for r in caplog.records if r.levelno >= logging.ERROR]
    assert len(errors) <= 1 and all("\n" not in r.getMessage() for r in errors)


@pytest.mark.parametrize("command", FREE)
def test_help_style(command: str, capsys) -> None:
    assert _code([command, "--help"]) == 0
    out = capsys.readouterr().out
    example = out.split("Example:\n", 1)[1].splitlines()[0]
    assert "preempt " in example
    assert "(default: None)" not in out and "(default: False)" not in out


@pytest.mark.parametrize(
    "sub", ["reactive", "preemptive", "breakeven", "observed", "decide", "graph"]
)
def test_makespan_help_defaults_once(sub: str, capsys) -> None:
    assert _code(["makespan", sub, "--help"]) == 0
    out = capsys.readouterr().out
    assert "(default: None)" not in out
    assert "--seed" not in out or "(default: 0)" in out
