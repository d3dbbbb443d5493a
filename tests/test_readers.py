"""`preempt.readers`, `preempt.tables` and `preempt.yamlio` (issue 28): every user file
is read bounded: regular files only, a size cap, strict and shallow JSON, YAML whose
aliases cannot expand, no compression guessed from a name, short quotes in messages."""

from __future__ import annotations

import gzip
import os
import subprocess
import sys
import threading
from pathlib import Path

import pytest

from preempt import readers, tables
from preempt.yamlio import DocumentError, load_file, load_text

#: 409 bytes of YAML that stand for 9^9 strings once expanded ("billion laughs")
_LEVELS = zip("abcdefgh", "bcdefghi", strict=True)
BOMB = (
    "a: &a ["
    + ",".join(['"lol"'] * 9)
    + "]\n"
    + "".join(f"{n}: &{n} [" + ",".join([f"*{p}"] * 9) + "]\n" for p, n in _LEVELS)
)
#: the most memory a process reading a hostile file may reach
PEAK_RSS_MB = 200


def peak_rss_mb(code: str) -> float:
    """Run `code` in a fresh interpreter and return its peak RSS (MB): VmHWM, which exec
    resets (ru_maxrss would keep the forking test process's)."""
    probe = f"{code}\nprint(open('/proc/self/status').read())"
    out = subprocess.run(
        [sys.executable, "-c", probe], capture_output=True, text=True, timeout=60, check=True
    )
    (line,) = [x for x in out.stdout.splitlines() if x.startswith("VmHWM:")]
    return int(line.split()[1]) / 1024  # kB


@pytest.fixture
def fifo(tmp_path: Path) -> Path:
    path = tmp_path / "pipe.yaml"
    os.mkfifo(path)
    return path


def _returns_soon(call) -> object:
    """`call()`'s outcome, failing the test if it blocks (a FIFO opened for reading would)."""
    outcome: list[object] = []
    thread = threading.Thread(target=lambda: outcome.append(_outcome(call)), daemon=True)
    thread.start()
    thread.join(10)
    assert outcome, "the call blocked"
    return outcome[0]


def _outcome(call) -> object:
    try:
        return call()
    except Exception as err:  # the test inspects it
        return err


@pytest.mark.parametrize("kind", ["fifo", "device", "folder"])
def test_only_a_regular_file_is_opened(kind: str, fifo: Path, tmp_path: Path) -> None:
    path = {"fifo": fifo, "device": Path("/dev/zero"), "folder": tmp_path}[kind]
    err = _returns_soon(lambda: readers.read_bytes(path, "a counts file"))
    assert isinstance(err, readers.InputFileError)
    assert str(err).startswith(f"{path}: ") and "not a regular file" in str(err)


def test_a_missing_or_oversized_file_is_one_line(tmp_path: Path) -> None:
    with pytest.raises(readers.InputFileError, match="no such file"):
        readers.read_text(tmp_path / "none.yaml", "a counts file")
    big = tmp_path / "big.json"
    big.write_bytes(b" " * 101)
    with pytest.raises(readers.InputFileError, match="101 bytes, over the 100 bytes"):
        readers.read_text(big, "a metrics file", limit=100)
    assert readers.read_text(big, "a metrics file", limit=101) == " " * 101


@pytest.mark.parametrize("constant", ["NaN", "Infinity", "-Infinity"])
def test_json_is_strict(constant: str) -> None:
    with pytest.raises(readers.InputFileError, match="no NaN or infinity"):
        readers.parse_json(f'{{"x": {constant}}}', "m.json")


def test_json_keys_are_unique_and_nesting_capped() -> None:
    with pytest.raises(readers.InputFileError, match="'a' appears twice"):
        readers.parse_json('{"a": 1, "a": 2}', "m.json")
    deep = readers.MAX_DEPTH
    assert readers.parse_json("[" * deep + "]" * deep, "m.json") is not None
    for depth in (deep + 1, 100_000):  # the second: past Python's recursion limit
        with pytest.raises(readers.InputFileError, match=f"deeper than {deep} levels"):
            readers.parse_json("[" * depth + "]" * depth, "m.json")


def test_quotes_are_short() -> None:
    huge = "x" * 10_000_000
    assert len(readers.quote(huge)) <= readers.QUOTE_CHARS
    assert len(readers.quote([huge] * 1000)) <= readers.QUOTE_CHARS
    assert readers.quote("tp") == "'tp'"


def test_the_alias_bomb_is_refused_small() -> None:
    assert len(BOMB) <= 409
    with pytest.raises(DocumentError, match=r"line \d+: its aliases expand to over"):
        load_text(BOMB, "bomb.yaml")


def test_the_alias_bomb_costs_little_memory(tmp_path: Path) -> None:
    (tmp_path / "bomb.yaml").write_text(BOMB)
    code = (
        "from preempt.yamlio import DocumentError, load_file\n"
        f"try:\n    load_file({str(tmp_path / 'bomb.yaml')!r})\nexcept DocumentError:\n    pass"
    )
    assert peak_rss_mb(code) < PEAK_RSS_MB


def test_modest_aliases_and_merges_still_read() -> None:
    text = "base: &b {mts_s: 20, mtf_s: 45}\ntimes:\n  <<: *b\n  mtf_s: 50\nlist: [*b, *b]\n"
    doc = load_text(text, "t.yaml")
    assert doc["times"] == {"mts_s": 20, "mtf_s": 50} and doc["list"][1]["mts_s"] == 20


def test_an_alias_inside_its_own_value_is_refused() -> None:
    with pytest.raises(DocumentError, match=r"\*a refers to a value holding it"):
        load_text("a: &a [1, *a]\n", "r.yaml")


def test_yaml_nesting_is_capped() -> None:
    for text in ("[" * 100_000 + "]" * 100_000, "".join(f"{' ' * i}k:\n" for i in range(200))):
        with pytest.raises(DocumentError, match="deeper than"):
            load_text(text, "deep.yaml")


@pytest.mark.parametrize(
    ("text", "line"),
    [("counts:\n\ttp: 1\n", 2), ("counts:\n  tp: 1\n  \tfn: 2\n", 3)],
)
def test_a_tab_indent_is_named(text: str, line: int) -> None:
    with pytest.raises(DocumentError) as err:
        load_text(text, "c.yaml")
    assert (
        str(err.value) == f"c.yaml: line {line}: a tab indents this line; YAML indents with spaces"
    )


@pytest.mark.parametrize(
    "text",
    [
        "counts:\n  tp: 51\n  TP: 0\n",
        "counts:\n  tp: 51\n  tp: 0\n",
        '{"counts": {"tp": 51, "TP": 0}}',
        '{"counts": {"tp": 51, "tp": 0}}',
    ],
)
def test_a_key_repeated_or_repeated_but_for_case_is_refused(text: str) -> None:
    with pytest.raises(DocumentError, match="repeats 'tp'"):
        load_text(text, "c.json" if text.startswith("{") else "c.yaml")


def test_load_file_is_bounded(tmp_path: Path, fifo: Path) -> None:
    err = _returns_soon(lambda: load_file(fifo))
    assert isinstance(err, DocumentError) and "FIFO" in str(err)
    big = tmp_path / "big.yaml"
    big.write_text("a: 1\n" + "#" * (2 * 1024 * 1024))
    with pytest.raises(DocumentError, match="bytes, over the"):
        load_file(big)


def test_a_table_is_never_decompressed_by_its_name(tmp_path: Path) -> None:
    path = tmp_path / "scores.csv.gz"
    path.write_bytes(gzip.compress(b"attempt,time_s,score,outcome\n" + b"a,0,0.5,success\n" * 1000))
    with pytest.raises(readers.InputFileError, match=r"not UTF-8 text.*compressed file is not"):
        tables.table(path, "a scores file")


def test_a_wide_or_endless_header_is_refused_before_pandas(tmp_path: Path) -> None:
    wide = tmp_path / "wide.csv"
    wide.write_text(",".join(f"c{i}" for i in range(5000)) + "\n")
    with pytest.raises(readers.InputFileError, match="5000 columns, over 1000"):
        tables.table(wide, "a scores file")
    endless = tmp_path / "endless.csv"
    endless.write_text("c" * (tables.MAX_HEADER_BYTES + 10))
    with pytest.raises(readers.InputFileError, match="header is over"):
        tables.table(endless, "a scores file")


def test_a_table_parse_error_is_one_line(tmp_path: Path) -> None:
    path = tmp_path / "bad.csv"
    path.write_text('a,b\n1,2\n3,4,5,6\n"open\n')
    with pytest.raises(readers.InputFileError) as err:
        tables.table(path, "a scores file")
    assert str(err.value).startswith(f"{path}: not a readable CSV") and "\n" not in str(err.value)


def test_reading_dev_zero_or_a_gz_bomb_as_a_table_costs_little_memory(tmp_path: Path) -> None:
    bomb = tmp_path / "s.csv.gz"
    rows = b"attempt,time_s,score,outcome\n" + b"a,0,0.5,success\n" * 2_000_000  # 32 MB
    bomb.write_bytes(gzip.compress(rows, compresslevel=1))
    code = "from preempt import readers, tables\n" + "".join(
        f"try:\n    tables.table({path!r}, 'scores')\nexcept readers.InputFileError:\n    pass\n"
        for path in ("/dev/zero", str(bomb))
    )
    assert peak_rss_mb(code) < PEAK_RSS_MB
