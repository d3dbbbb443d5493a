"""Validation's limits: what a malformed input may cost (time, memory) and how it is named.

A path named `.csv` may be a FIFO, a link to a device, a directory, a huge or junk file;
each is a one-line problem of that file, the other files are still checked, and memory
stays bounded by the limits, not by the input.
"""

from __future__ import annotations

import io
import os
import re
import subprocess
import sys
from datetime import UTC, datetime, timedelta
from pathlib import Path

import numpy as np
import pytest

from preempt import cli
from preempt.data import validate
from preempt.data.contact import ContactRule
from preempt.data.preprocess import Settings, build_store
from preempt.data.synthetic import FOLDERS, SyntheticDataset
from preempt.data.validate import (
    Limits,
    ValidationError,
    diagnose,
    parse_bytes,
    parse_file,
    validate_paths,
)

#: `preempt ARGS` in a fresh interpreter, which prints its own peak RSS (KiB) last. Why
#: VmHWM and not getrusage's ru_maxrss: the latter survives exec, so a child forked from
#: a large pytest process would report the parent's size.
RUN_CLI = (
    "import re, sys\n"
    "from pathlib import Path\n"
    "from preempt import cli\n"
    "rc = cli.main(sys.argv[1:])\n"
    "peak = re.search(r'VmHWM:\\s*(\\d+)', Path('/proc/self/status').read_text())[1]\n"
    "sys.stdout.write(f'\\nRSS {peak}\\n')\n"
    "sys.exit(rc)\n"
)


def good_csv(n_lines: int) -> bytes:
    """A reactive attempt of `n_lines` samples 20 ms apart (CRLF, like the real files)."""
    start = datetime(2022, 9, 13, 18, 38, 50, 301504, tzinfo=UTC)
    lines = [
        f"{(start + timedelta(milliseconds=20 * k)).isoformat(' ')},0.6,0.5,-0.5,-0.05,0.09,"
        "0.068,1,-50\r\n"
        for k in range(n_lines)
    ]
    return "".join(lines).encode()


def run_cli(*args: str, timeout: float = 60) -> tuple[int, str, int]:
    """(exit status, stdout, peak RSS in bytes) of `preempt ARGS` in a subprocess."""
    done = subprocess.run(
        [sys.executable, "-c", RUN_CLI, *args], capture_output=True, text=True, timeout=timeout
    )
    out, _, rss = done.stdout.rpartition("\nRSS ")
    return done.returncode, out, int(rss) * 1024


def test_fifo_named_csv_is_refused_at_once(tmp_path: Path) -> None:
    os.mkfifo(tmp_path / "x.csv")
    (tmp_path / "ok.csv").write_bytes(good_csv(3))
    rc, out, _ = run_cli("validate", str(tmp_path), timeout=30)  # a read would block for ever
    assert rc == 1
    assert out.splitlines() == [
        f"{tmp_path / 'x.csv'}:0: a FIFO, not a regular file: refused unread"
    ]


@pytest.mark.skipif(not Path("/dev/zero").exists(), reason="needs /dev/zero")
def test_link_to_dev_zero_is_refused_at_once(tmp_path: Path) -> None:
    (tmp_path / "zero.csv").symlink_to("/dev/zero")
    rc, out, _ = run_cli("validate", str(tmp_path / "zero.csv"), timeout=30)
    assert rc == 1
    assert out.strip() == (
        f"{tmp_path / 'zero.csv'}:0: a character device (a link to /dev/zero), "
        "not a regular file: refused unread"
    )


def test_directory_named_csv_is_refused(tmp_path: Path) -> None:
    (tmp_path / "d.csv").mkdir()
    (tmp_path / "ok.csv").write_bytes(good_csv(3))
    n, problems = validate_paths([tmp_path], progress=False)
    assert n == 2
    assert [str(p) for p in problems] == [
        f"{tmp_path / 'd.csv'}:0: a directory, not a regular file: refused unread"
    ]


def test_huge_field_is_a_problem_of_its_line_and_other_files_are_still_checked(
    tmp_path: Path,
) -> None:
    lines = good_csv(3).decode().splitlines(keepends=True)
    lines[1] = lines[1].replace("0.5,", "0." + "0" * 200_000 + "5,", 1)  # a 200 kB field
    (tmp_path / "a_long.csv").write_text("".join(lines))
    (tmp_path / "b_nan.csv").write_bytes(good_csv(3).replace(b"-0.5", b"nan", 1))
    (tmp_path / "c_ok.csv").write_bytes(good_csv(3))
    n, problems = validate_paths([tmp_path], progress=False)
    assert n == 3
    assert [str(p) for p in problems] == [
        f"{tmp_path / 'a_long.csv'}:2: line over 65536 bytes: no field of the format is this "
        "long (limit: --max-line-bytes)",
        f"{tmp_path / 'b_nan.csv'}:1: F_z is 'nan': NaN or infinite",
    ]


def test_a_long_line_that_parses_is_still_refused() -> None:
    """pyarrow reads `0.000...05` of any length; the fast path refuses it as validate does."""
    data = good_csv(3).replace(b"0.5,", b"0." + b"0" * 70_000 + b"5,", 1)
    parsed, problems = parse_bytes(data, "f.csv")
    assert parsed is None
    assert [p.line for p in problems] == [1]
    assert parse_bytes(data, "f.csv", Limits(max_line_bytes=validate.CSV_FIELD_LIMIT))[0]


def test_problems_are_capped_while_collected() -> None:
    lines = good_csv(1000).replace(b",1,-50", b",7,-50")  # a bad label on every line
    problems = diagnose(lines, "f.csv", Limits(max_problems=3))
    assert [str(p) for p in problems] == [
        "f.csv:1: label '7' is not 0 or 1",
        "f.csv:2: label '7' is not 0 or 1",
        "f.csv:3: label '7' is not 0 or 1",
        "f.csv:0: ... 997 more",
    ]


def test_file_over_the_size_limit_is_refused_unread(tmp_path: Path) -> None:
    path = tmp_path / "big.csv"
    path.write_bytes(good_csv(20_000))  # 1.3 MiB
    assert [str(p) for p in parse_file(path, limits=Limits(max_file_mb=1))[1]] == [
        f"{path}:0: 1.3 MiB, over the 1 MiB limit (--max-file-mb): refused unread"
    ]


def test_a_file_of_several_chunks_parses_as_its_bytes_do(tmp_path: Path) -> None:
    """Over one chunk the head is parsed first: a clean file and a file with a faulty tail
    are read whole; a file whose head is faulty is diagnosed streaming from disk."""
    clean = good_csv(30_000)  # 2.1 MB, more than one chunk
    lines = clean.splitlines(keepends=True)
    faulty_tail = b"".join([*lines[:-1], lines[-1].replace(b",1,-50", b",0,-50")])
    faulty_head = b"".join([lines[0].replace(b"-0.5", b"inf"), *lines[1:]])
    for name, data in (("clean", clean), ("tail", faulty_tail), ("head", faulty_head)):
        path = tmp_path / f"{name}.csv"
        path.write_bytes(data)
        from_disk, from_bytes = parse_file(path, "f.csv"), parse_bytes(data, "f.csv")
        assert from_disk[1] == from_bytes[1]
        assert (from_disk[0] is None) == (from_bytes[0] is None) == (name != "clean")
    parsed = parse_file(tmp_path / "clean.csv")[0]
    assert parsed is not None and parsed.n_samples == 30_000
    assert np.diff(parsed.time_us).tolist() == [20_000] * 29_999


def test_an_overlong_line_is_skipped_not_held() -> None:
    lines = validate._lines(io.BytesIO(b"ab\nlong line\ncd"), 5, chunk_bytes=3)
    assert list(lines) == [(b"ab", True), (None, True), (b"cd", False)]


def test_preprocess_applies_its_limits(synthetic: SyntheticDataset) -> None:
    settings = Settings(
        experiments=dict(FOLDERS), contact=ContactRule(), limits=Limits(max_file_mb=0.01)
    )
    with pytest.raises(ValidationError) as caught:
        build_store(synthetic.tree, settings)
    assert all("over the 0.01 MiB limit" in p.message for p in caught.value.problems)


def test_validate_flags(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "ok.csv"
    path.write_bytes(good_csv(3))
    assert cli.main(["validate", str(path), "--no-progress", "--max-line-bytes", "80"]) == 0
    assert cli.main(["validate", str(path), "--max-line-bytes", "50", "--max-problems", "1"]) == 1
    out = capsys.readouterr().out.splitlines()
    assert out == [
        f"{path}:1: line over 50 bytes: no field of the format is this long "
        "(limit: --max-line-bytes)",
        f"{path}:0: ... 2 more",
    ]
    for flag, value in (("--max-line-bytes", "1000000"), ("--max-problems", "0")):
        with pytest.raises(SystemExit) as refused:  # argparse: the flag's range, exit 2
            cli.main(["validate", str(path), flag, value])
        assert refused.value.code == 2
        assert f"argument {flag}" in capsys.readouterr().err


@pytest.mark.skipif(not Path("/proc/self/status").exists(), reason="needs Linux's /proc")
def test_junk_file_is_checked_in_bounded_memory(tmp_path: Path) -> None:
    """150 MB of binary junk within --max-file-mb: diagnosed streaming, RSS under 200 MB
    (reading it whole would alone take 150 MB); 200 MB over the limit: refused by size."""
    junk = tmp_path / "junk.csv"
    rng = np.random.default_rng(0)
    with junk.open("wb") as f:
        for _ in range(150):  # 1 MB blocks of random bytes, a line break every 4 kB
            block = rng.integers(0, 256, 2**20, dtype=np.uint8)
            block[(block == 0x0A) | (block == 0x0D)] = 0xFF
            block[4095::4096] = 0x0A
            f.write(block.tobytes())
    rc, out, rss = run_cli("validate", str(junk), "--max-file-mb", "160")
    assert rc == 1 and rss < 200e6, rss
    lines = out.splitlines()
    assert lines[0].startswith(f"{junk}:1: not UTF-8 text")
    alike = [re.search(r"the same on (line \d+|(\d+) more lines)", line) for line in lines[:-1]]
    listed = sum(1 + (0 if m is None else int(m[2] or 1)) for m in alike)
    assert listed == 20  # some junk lines fault alike and are printed once, with their lines
    assert lines[-1] == f"{junk}:0: ... 38380 more"  # 38400 lines of 4 KiB, 20 listed
    with junk.open("r+b") as f:
        f.truncate(200 * 2**20)
    rc, out, rss = run_cli("validate", str(junk))
    assert rc == 1 and rss < 200e6, rss
    refused = f"{junk}:0: 200.0 MiB, over the 64 MiB limit (--max-file-mb): refused unread"
    assert out.strip() == refused


def test_preprocess_refuses_a_fifo_and_a_device_at_once(tmp_path: Path) -> None:
    raw = tmp_path / "raw"
    for folder in FOLDERS.values():
        (raw / folder).mkdir(parents=True)
        (raw / folder / "ok.csv").write_bytes(good_csv(3))
    training = raw / FOLDERS["training"]
    os.mkfifo(training / "x.csv")
    (training / "z.csv").symlink_to("/dev/zero")  # read, it would never end
    code = (
        "import sys\n"
        "from preempt.data.contact import ContactRule\n"
        "from preempt.data.preprocess import Settings, build_store\n"
        "from preempt.data.synthetic import FOLDERS\n"
        "from preempt.data.validate import ValidationError\n"
        "try:\n"
        "    build_store(sys.argv[1], Settings(dict(FOLDERS), ContactRule()))\n"
        "except ValidationError as err:\n"
        "    print('\\n'.join(map(str, err.problems)))\n"
    )
    done = subprocess.run(
        [sys.executable, "-c", code, str(raw)], capture_output=True, text=True, timeout=60
    )
    assert done.stdout.splitlines() == [
        f"{training / 'x.csv'}:0: unexpected entry (not an attempt CSV)",
        f"{training / 'z.csv'}:0: unexpected entry (not an attempt CSV)",
    ]
