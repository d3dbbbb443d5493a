"""The command line as a new user meets it: fast answers, typos named with their fix, no
abbreviations, SIGTERM handled as Ctrl-C (issue 26)."""

from __future__ import annotations

import argparse
import json
import logging
import os
import re
import resource
import shlex
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path
from types import SimpleNamespace

import pytest

from preempt import cli, config
from preempt.config import ConfigError
from preempt.data.store import Store
from preempt.paths import PROJECT_ROOT
from preempt.stages import _defaults
from preempt.stages._defaults import params_or_defaults
from preempt.stages._help import CommandParser, nearest

PREEMPT = str(Path(sys.executable).with_name("preempt"))
CALCULATOR = [
    "makespan",
    "preemptive",
    "--p-success",
    "0.6",
    "--catch-rate",
    "0.85",
    "--false-abort-rate",
    "0.10",
    "--undecided-rate",
    "0.05",
    "--mts",
    "20",
    "--mtf",
    "45",
    "--mtn",
    "8",
]
#: what a calculator must not import: each costs from a quarter of a second to seconds
HEAVY = ("pandas", "torch", "scipy", "sympy", "matplotlib", "hydra", "omegaconf", "lightning")


def _best_of_three(argv: list[str]) -> tuple[float, float]:
    """The fastest of three runs of `preempt argv`: (wall, CPU) seconds. CPU time (user +
    system) hardly grows when other jobs share the cores; wall time does."""
    runs = []
    for _ in range(3):
        before, start = resource.getrusage(resource.RUSAGE_CHILDREN), time.perf_counter()
        subprocess.run([PREEMPT, *argv], capture_output=True, check=True, timeout=120)
        wall, after = time.perf_counter() - start, resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu = after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime
        runs.append((wall, cpu))
    return min(w for w, _ in runs), min(c for _, c in runs)


ANSWER_AND_HELP = pytest.mark.parametrize(
    "argv", [CALCULATOR, [*CALCULATOR[:2], "--help"]], ids=["run", "help"]
)


@ANSWER_AND_HELP
def test_the_calculator_needs_under_a_second_of_cpu(argv: list[str]) -> None:
    assert _best_of_three(argv)[1] < 1.0  # it was 2 s before the heavy imports were deferred


@ANSWER_AND_HELP
def test_the_calculator_answers_within_a_second(argv: list[str]) -> None:
    if os.getloadavg()[0] > (os.cpu_count() or 1):
        pytest.skip("more runnable jobs than cores: wall time measures the others")
    assert _best_of_three(argv)[0] < 1.0


@pytest.mark.parametrize("sub", ["reactive", "preemptive", "observed", "decide", "stage"])
def test_parsing_and_answering_import_nothing_heavy(sub: str, tmp_path: Path) -> None:
    """The robust form of the timing test: after parsing (and, for the calculators, after
    answering) none of the heavy packages is loaded."""
    counts = tmp_path / "counts.yaml"
    counts.write_text(
        "counts: {tp: 5, fn: 1, tn: 9, fp: 1, ncs: 3, ncf: 1}\n"
        "times: {mts_s: 20, mtf_s: 45, mtn_s: 8}\n"
    )
    argv = {
        "reactive": ["makespan", "reactive", "--p-success", "0.5", "--mts", "32", "--mtf", "69"],
        "preemptive": CALCULATOR,
        "observed": ["makespan", "observed", str(counts)],
        "decide": ["makespan", "decide", str(counts), "--draws", "200"],
        "stage": ["makespan", "stage", "--help"],
    }[sub]
    code = (
        "import sys\nfrom preempt import cli\n"
        f"try:\n    cli.main({argv!r})\nexcept SystemExit:\n    pass\n"
        f"print(sorted({{m.split('.')[0] for m in sys.modules}} & set({HEAVY!r})))\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert done.stdout.strip().splitlines()[-1] == "[]", done.stdout + done.stderr


def _error(argv: list[str], capsys: pytest.CaptureFixture[str]) -> str:
    """stderr of `preempt argv`, which must exit 2."""
    with pytest.raises(SystemExit) as exc:
        cli.main(argv)
    assert exc.value.code == 2
    return capsys.readouterr().err


@pytest.mark.parametrize(
    ("typed", "meant"),
    [("--catch", "--catch-rate"), ("--false", "--false-abort-rate"), ("--p-sucess", "--p-success")],
)
def test_a_typo_or_abbreviation_names_the_option_meant(
    typed: str, meant: str, capsys: pytest.CaptureFixture[str]
) -> None:
    argv = [typed if a == meant else a for a in CALCULATOR]
    err = _error(argv, capsys)
    assert f"unknown option {typed}; did you mean {meant}?" in err
    assert err.startswith("usage: preempt makespan preemptive "), err  # its own usage


def test_a_typo_of_a_required_option_is_named_before_it_is_missing(
    capsys: pytest.CaptureFixture[str],
) -> None:
    typo = ["makespan", "reactive", "--p-sucess", "0.5", "--mts", "32", "--mtf", "69"]
    err = _error(typo, capsys)
    assert "unknown option --p-sucess; did you mean --p-success?" in err
    assert "required" not in err
    assert err.startswith("usage: preempt makespan reactive ")


def test_a_stray_argument_gets_the_subcommands_usage(capsys: pytest.CaptureFixture[str]) -> None:
    err = _error([*CALCULATOR, "extra"], capsys)
    assert err.startswith("usage: preempt makespan preemptive ")
    assert "unrecognized arguments: extra" in err


def test_a_misspelt_subcommand_names_the_one_meant(capsys: pytest.CaptureFixture[str]) -> None:
    err = _error(["makespan", "preemtive", "--mts", "20"], capsys)
    assert "did you mean preemptive?" in err
    assert err.startswith("usage: preempt makespan ")
    assert "did you mean makespan?" in _error(["makespann", "reactive"], capsys)


def test_negative_numbers_and_attached_values_are_not_typos(
    capsys: pytest.CaptureFixture[str],
) -> None:
    err = _error(["makespan", "reactive", "--p-success=0.5", "--mts", "-3", "--mtf", "69"], capsys)
    assert "unknown option" not in err
    assert "--mts" in err  # the range error of the negative time, not a typo


def _parsers(parser: argparse.ArgumentParser) -> list[argparse.ArgumentParser]:
    """`parser` and every subparser below it."""
    found = [parser]
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in dict.fromkeys(action.choices.values()):
                found += _parsers(sub)
    return found


@pytest.mark.parametrize("name", list(cli.COMMANDS))
def test_no_parser_accepts_abbreviations(name: str) -> None:
    parsers = _parsers(cli.build_parser(name))
    assert len(parsers) > len(cli.COMMANDS)
    for parser in parsers:
        assert isinstance(parser, CommandParser), parser.prog
        assert parser.allow_abbrev is False, parser.prog


def test_nearest_prefers_the_one_option_a_prefix_abbreviates() -> None:
    options = ["--undecided-rate", "--undecided-success-rate", "--false-abort-rate"]
    assert nearest("--false", options) == "--false-abort-rate"
    assert nearest("--undecided", options) == "--undecided-rate"
    assert nearest("--zzz", options) is None


def _fake_command(run: object) -> object:
    module = SimpleNamespace(__doc__="fake", add_arguments=lambda parser: None, run=run)
    return lambda name: module


def test_sigterm_is_an_interrupt_that_exits_143(
    monkeypatch: pytest.MonkeyPatch, caplog: pytest.LogCaptureFixture
) -> None:
    """A real SIGTERM to this process while a command runs: the handler that `main` installs
    raises (so `preempt.io`'s writers clean up) and `main` returns 128 + 15."""
    seen = {}

    def run(args: argparse.Namespace) -> int:
        seen["handler"] = signal.getsignal(signal.SIGTERM)
        os.kill(os.getpid(), signal.SIGTERM)
        time.sleep(10)  # the signal interrupts this
        return 0

    before = signal.getsignal(signal.SIGTERM)
    monkeypatch.setattr(cli.importlib, "import_module", _fake_command(run))
    start = time.perf_counter()
    assert cli.main(["detect"]) == 143 == cli.EXIT_TERMINATED
    assert time.perf_counter() - start < 5
    assert seen["handler"] is cli._terminate
    assert "terminated (SIGTERM)" in caplog.text
    assert signal.getsignal(signal.SIGTERM) is before  # the caller's handler is back


def test_ctrl_c_still_exits_130(monkeypatch: pytest.MonkeyPatch) -> None:
    def run(args: argparse.Namespace) -> int:
        raise KeyboardInterrupt

    monkeypatch.setattr(cli.importlib, "import_module", _fake_command(run))
    assert cli.main(["detect"]) == 130 == cli.EXIT_INTERRUPTED


def _answer(argv: list[str], capsys: pytest.CaptureFixture[str]) -> str:
    assert cli.main(argv) == 0
    return capsys.readouterr().out


def test_one_number_is_recommended_with_its_rule(capsys: pytest.CaptureFixture[str]) -> None:
    words = _answer(CALCULATOR, capsys).splitlines()
    assert [line for line in words if "recommended" in line] == [words[0]]
    assert words[0].startswith("Preemptive makespan: 32.778 s")
    assert words[1].startswith("  rule: the derived form, one 1 s step per attempt")
    assert "use this" not in "\n".join(words)
    same = _answer([*CALCULATOR, "--same-attempts"], capsys).splitlines()
    assert same[0].startswith("Preemptive makespan: 30.926 s")
    assert same[1].startswith("  rule: the continuous form, as MTS/MTF/MTN are measured")


@pytest.mark.parametrize("same", [False, True])
def test_the_recommended_number_in_json(same: bool, capsys: pytest.CaptureFixture[str]) -> None:
    flags = ["--same-attempts"] if same else []
    out = json.loads(_answer([*CALCULATOR, *flags, "--json"], capsys))
    rec, form = out["recommended"], "continuous_s" if same else "derived_s"
    assert rec["form"] == form and rec["makespan_s"] == out[form]
    assert rec["reactive_s"] == out["reactive_baseline"][form]
    assert rec["saved_s"] == pytest.approx(rec["reactive_s"] - rec["makespan_s"])
    assert ("continuous" if same else "derived") in rec["rule"].split(",")[0]
    reactive = ["makespan", "reactive", "--p-success", "0.5", "--mts", "32", "--mtf", "69"]
    rec = json.loads(_answer([*reactive, *flags, "--json"], capsys))["recommended"]
    assert rec["makespan_s"] == pytest.approx(101.0 if same else 103.0)  # 32 + 69 (+ 2 steps)


def _help(argv: list[str], capsys: pytest.CaptureFixture[str]) -> str:
    with pytest.raises(SystemExit) as exc:
        cli.main([*argv, "--help"])
    assert exc.value.code == 0
    return capsys.readouterr().out


def _example_lines(text: str) -> list[str]:
    """The command lines of a help text's examples, continuation lines joined."""
    joined = re.sub(r" \\\n\s+", " ", text)
    return [line.strip() for line in joined.splitlines() if line.strip().startswith("preempt ")]


@pytest.mark.parametrize("name", list(cli.COMMANDS))
def test_no_example_lost_its_line_continuation(
    name: str, capsys: pytest.CaptureFixture[str]
) -> None:
    """A `\\` left single in a docstring joins two lines with a run of spaces."""
    for line in _example_lines(_help([name], capsys)):
        assert not re.search(r"\S {3,}--", line), line


def test_the_graph_example_names_a_file_that_exists(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    (example,) = _example_lines(_help(["makespan", "graph"], capsys))
    argv = shlex.split(example)[1:]
    monkeypatch.chdir(PROJECT_ROOT)
    assert cli.main(argv) == 0
    assert "expected time to absorption" in capsys.readouterr().out


def test_own_folders_need_no_params_file(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, caplog: pytest.LogCaptureFixture
) -> None:
    """validate and preprocess on a user's folders, from a folder without params.yaml."""
    shutil.copytree(PROJECT_ROOT / "examples" / "attempts", tmp_path / "attempts")
    monkeypatch.chdir(tmp_path)
    caplog.set_level(logging.INFO)
    assert not Path("params.yaml").exists()
    assert cli.main(["validate", "attempts", "--no-progress"]) == 0
    roles = ["--experiment", "training=my-training", "--experiment", "reactive=my-reactive"]
    assert cli.main(["preprocess", "--raw", "attempts", "--out", "store", *roles]) == 0
    assert "no --params: the package's defaults" in caplog.text
    assert set(Store.load("store").attempts["experiment"]) == {"training", "reactive"}


def test_the_defaults_are_conf_composed() -> None:
    assert params_or_defaults(None) == config.compose()
    assert params_or_defaults(PROJECT_ROOT / "params.yaml") == config.load_params(
        PROJECT_ROOT / "params.yaml"
    )


def test_without_defaults_installed_the_error_names_params(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(_defaults, "CONF_DIR", tmp_path / "conf")
    with pytest.raises(ConfigError, match=r"give --params params\.yaml"):
        params_or_defaults(None)
