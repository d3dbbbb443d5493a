"""Issue 28's hostile inputs over the CLI: each one line, exit 2, nothing written.

The calculator (`makespan observed / decide / graph`) and `threshold` on an alias bomb,
`/dev/zero`, a FIFO, deep JSON, tab indents, counts keys that differ only in case, a
gzip bomb named `.csv.gz`, a 100 000-column header, and a scores file whose
cross-validated makespan is undefined; the bomb and `/dev/zero` through the whole
command in a fresh process, its peak memory measured.
"""

from __future__ import annotations

import gzip
import logging
import os
import subprocess
import sys
from pathlib import Path

import pytest

from preempt.cli import main

#: 9^9 strings once expanded, in a few hundred bytes ("billion laughs")
BOMB = (
    "a: &a ["
    + ",".join(['"lol"'] * 9)
    + "]\n"
    + "".join(
        f"{n}: &{n} [" + ",".join([f"*{p}"] * 9) + "]\n"
        for p, n in zip("abcdefgh", "bcdefghi", strict=True)
    )
)
COUNTS = (
    "counts: {tp: 5, fn: 1, tn: 4, fp: 1, ncs: 1, ncf: 1}\n"
    "times: {mts_s: 20, mtf_s: 45, mtn_s: 8}\n"
)
CALCULATOR = ("observed", "decide", "graph")
PEAK_RSS_MB = 200


def _code(argv: list[str]) -> int:
    try:
        return main(argv)
    except SystemExit as exc:
        return int(exc.code or 0)


def _one_error(caplog: pytest.LogCaptureFixture, capsys: pytest.CaptureFixture[str]) -> str:
    err = capsys.readouterr().err + caplog.text
    errors = [r.getMessage() for r in caplog.records if r.levelno >= logging.ERROR]
    assert "Traceback" not in err and len(errors) == 1 and "\n" not in errors[0], err
    return errors[0]


def _file(tmp_path: Path, kind: str) -> Path:
    """A hostile input of `kind` under `tmp_path` (or /dev/zero)."""
    path = tmp_path / "in.yaml"
    if kind == "device":
        return Path("/dev/zero")
    if kind == "fifo":
        os.mkfifo(path)
    else:
        path.write_text(
            {
                "bomb": BOMB,
                "deep json": "[" * 100_000 + "]" * 100_000,
                "tabs": "counts:\n\ttp: 5\n",
                "case": COUNTS.replace("tp: 5,", "tp: 51, TP: 0,"),
                "long": f"name: {'x' * 100_000}\n",
            }[kind]
        )
    return path


@pytest.mark.parametrize("command", CALCULATOR)
@pytest.mark.parametrize(
    ("kind", "named"),
    [
        ("bomb", "its aliases expand to over"),
        ("device", "a device, not a regular file"),
        ("fifo", "a FIFO (named pipe), not a regular file"),
        ("deep json", "nested deeper than"),
        ("tabs", "line 2: a tab indents this line; YAML indents with spaces"),
        ("case", "the key 'TP' repeats 'tp'"),
        ("long", "a string of 100000 characters"),
    ],
)
def test_a_hostile_calculator_input_is_one_line(
    command: str,
    kind: str,
    named: str,
    tmp_path: Path,
    caplog: pytest.LogCaptureFixture,
    capsys: pytest.CaptureFixture[str],
) -> None:
    caplog.set_level(logging.ERROR)
    assert _code(["makespan", command, str(_file(tmp_path, kind))]) == 2
    message = _one_error(caplog, capsys)
    assert named in message and len(message) < 400


def _peak_rss_mb(argv: list[str]) -> tuple[int, float]:
    """`preempt argv` in a fresh process: its exit status and peak RSS (VmHWM, MB)."""
    probe = (
        "import sys\nfrom preempt.cli import main\nrc = main(sys.argv[1:])\n"
        "print([x for x in open('/proc/self/status') if x.startswith('VmHWM')][0])\n"
        "sys.exit(rc)"
    )
    out = subprocess.run(
        [sys.executable, "-c", probe, *argv], capture_output=True, text=True, timeout=120
    )
    return out.returncode, int(out.stdout.split()[-2]) / 1024


@pytest.mark.parametrize("kind", ["bomb", "device"])
def test_the_bomb_and_dev_zero_cost_little_memory(kind: str, tmp_path: Path) -> None:
    code, peak = _peak_rss_mb(["makespan", "graph", str(_file(tmp_path, kind))])
    assert code == 2 and peak < PEAK_RSS_MB


SCORES_HEADER = "attempt,time_s,score,outcome\n"


@pytest.mark.parametrize(
    ("kind", "named"),
    [
        ("device", "a device, not a regular file"),
        ("fifo", "a FIFO (named pipe), not a regular file"),
        ("gzip", "not UTF-8 text"),
        ("wide", "the header is over"),
    ],
)
def test_a_hostile_scores_file_is_one_line(
    kind: str,
    named: str,
    tmp_path: Path,
    caplog: pytest.LogCaptureFixture,
    capsys: pytest.CaptureFixture[str],
) -> None:
    path = tmp_path / "scores.csv.gz"
    if kind == "device":
        path = Path("/dev/zero")
    elif kind == "fifo":
        os.mkfifo(path)
    elif kind == "gzip":
        rows = (SCORES_HEADER + "a,0,0.5,success\n" * 100_000).encode()
        path.write_bytes(gzip.compress(rows, compresslevel=1))
    else:
        path.write_text(",".join(f"c{i}" for i in range(100_000)) + "\n")
    counts = tmp_path / "counts.yaml"
    assert _code(["threshold", str(path), "--counts", str(counts)]) == 2
    assert named in _one_error(caplog, capsys) and not counts.exists()


@pytest.mark.parametrize("as_json", [False, True])
def test_an_undefined_cross_validated_makespan_is_one_line(
    as_json: bool,
    tmp_path: Path,
    caplog: pytest.LogCaptureFixture,
    capsys: pytest.CaptureFixture[str],
) -> None:
    """Every success scored 0.999 and every failure 0: each fold's rule aborts every
    success, so Eq. 1 has no finite value (a TypeError in words, NaN in --json, before)."""
    rows = [
        f"a{a},{t / 10},{0.999 if a % 2 == 0 else 0.0},{'success' if a % 2 == 0 else 'failure'}"
        for a in range(6)
        for t in range(5)
    ]
    scores = tmp_path / "s.csv"
    scores.write_text(SCORES_HEADER + "\n".join(rows) + "\n")
    argv = ["threshold", str(scores), "--folds", "2", "--thresholds", "0.9"]
    assert _code(argv + (["--json"] if as_json else [])) == 2
    assert "the cross-validated makespan is undefined" in _one_error(caplog, capsys)
    assert "NaN" not in capsys.readouterr().out
