"""Which pipeline outputs can be byte-identical across runs, and which carry wall-clock facts.

Read-only analysis for the golden byte check (issue 24): for a project folder (a pipeline
copy after `dvc repro`, or the main checkout), every file of every output in its
dvc.lock is hashed, and each JSON/YAML/CSV/TSV/markdown output is searched for
wall-clock or host fields. A field counts when its key (a CSV column, a markdown table's
header cell) names a clock or host (`wall`, `elapsed`, `timestamp`, `hostname`, ...)
and holds a number; keys ending in `_s` are only listed as candidates, since most are
physical durations of the data (`duration_s`, `mts_s`), not timings of the run. Any
output is also searched for the project folder's absolute path (a pipeline copy's
differs from main's) and PDFs for metadata dates. Comparing the hashes of two runs
names the files that differ.

    python tests/determinism_probe.py ROOT [--json OUT]   # report on ROOT's outputs
    python tests/determinism_probe.py --diff A.json B.json  # files whose bytes differ
"""

from __future__ import annotations

import argparse
import csv
import hashlib
import itertools
import json
import re
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import yaml

#: a key that names a clock reading, a run's duration or the machine
CLOCK = re.compile(
    r"(^|_)wall(_|$)|elapsed|timestamp|hostname|(^|_)host($|_)|(^|_)pid($|_)|"
    r"(^|_)(started|finished|created)(_|$)|(^|_)date($|_)|datetime|(^|_)cpu_s$",
    re.IGNORECASE,
)
#: PDF metadata dates (a figure drawn twice differs in them unless they are fixed)
PDF_DATE = re.compile(rb"/(CreationDate|ModDate) ?\(D:\d")
#: files up to this size are searched for the project folder's absolute path
SEARCH_BYTES = 64 << 20
#: a key in seconds: a run's timing or a duration of the data; listed for review
SECONDS = re.compile(r"_s$")
TEXT_SUFFIXES = {".json": "json", ".yaml": "yaml", ".yml": "yaml", ".csv": ",", ".tsv": "\t"}
TEXT_SUFFIXES[".md"] = "markdown"
#: a markdown table's separator row (the line under its header)
SEPARATOR = re.compile(r"^\|\s*:?-{3,}")


def lock_output_paths(root: Path) -> list[str]:
    """The output paths recorded in `root`/dvc.lock (folders as folders)."""
    stages = yaml.safe_load((root / "dvc.lock").read_text())["stages"]
    return sorted({o["path"] for s in stages.values() for o in s.get("outs", [])})


def output_files(root: Path, outputs: list[str]) -> Iterator[Path]:
    """Every file of `outputs` under `root` (a folder's files, recursively)."""
    for rel in outputs:
        path = root / rel
        if path.is_file():
            yield path
        elif path.is_dir():
            yield from sorted(p for p in path.rglob("*") if p.is_file())


def md5(path: Path) -> str:
    """The file's md5, as DVC records it."""
    digest = hashlib.md5()  # DVC's content hash, not a security use
    with path.open("rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def keys(obj: Any, prefix: str = "") -> Iterator[str]:
    """The key path (`a.b[].c`) of every number (or null) in a parsed document: a
    description string under a clock-like key is not a reading."""
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield from keys(v, f"{prefix}.{k}" if prefix else str(k))
    elif isinstance(obj, list):
        seen: set[str] = set()
        for v in obj:
            for k in keys(v, f"{prefix}[]"):
                if k not in seen:
                    seen.add(k)
                    yield k
    elif obj is None or (isinstance(obj, int | float) and not isinstance(obj, bool)):
        yield prefix


def fields(path: Path) -> list[str]:
    """The key paths (JSON/YAML) or column names (CSV/TSV) of a text output; [] otherwise."""
    kind = TEXT_SUFFIXES.get(path.suffix.lower())
    try:
        if kind == "json":
            return list(keys(json.loads(path.read_text())))
        if kind == "yaml":
            return list(keys(yaml.safe_load(path.read_text())))
        if kind in (",", "\t"):
            with path.open(newline="") as f:
                return next(csv.reader(f, delimiter=kind), [])
        if kind == "markdown":
            return table_headers(path.read_text())
    except (ValueError, yaml.YAMLError, UnicodeDecodeError):
        return []
    return []


def table_headers(text: str) -> list[str]:
    """The header cells of every markdown table in `text`, each once."""
    lines = text.splitlines()
    cells: dict[str, None] = {}
    for head, below in itertools.pairwise(lines):
        if head.startswith("|") and SEPARATOR.match(below):
            cells |= dict.fromkeys(c.strip().strip("`") for c in head.strip("|").split("|"))
    return list(cells)


def names(key: str) -> list[str]:
    """The names along a key path (`a.b[].c` -> a, b, c)."""
    return [part.removesuffix("[]") for part in key.split(".")]


def is_clock(key: str) -> bool:
    """Whether any name along the key path names a clock (`wall_s.total` counts)."""
    return any(CLOCK.search(name) for name in names(key))


def host_facts(path: Path, root: Path) -> list[str]:
    """What in the file's bytes differs from machine to machine or run to run: the
    project folder's absolute path, PDF metadata dates."""
    if path.stat().st_size > SEARCH_BYTES:
        return []
    data = path.read_bytes()
    here = str(root.resolve())
    found = [f"the path {here}"] if here.encode() in data else []
    return found + (["PDF dates"] if path.suffix == ".pdf" and PDF_DATE.search(data) else [])


def probe(root: Path) -> dict[str, Any]:
    """{"files": {path: md5}, "clock": {path: [keys]}, "seconds": {path: [keys]},
    "host": {path: [facts]}, "absent": [outputs not on disk, so not scanned]}."""
    outputs = lock_output_paths(root)
    report: dict[str, Any] = {"files": {}, "clock": {}, "seconds": {}, "host": {}}
    report["absent"] = [rel for rel in outputs if not (root / rel).exists()]
    for path in output_files(root, outputs):
        rel = path.relative_to(root).as_posix()
        report["files"][rel] = md5(path)
        if facts := host_facts(path, root):
            report["host"][rel] = facts
        found = fields(path)
        clock = [k for k in found if is_clock(k)]
        seconds = [k for k in found if SECONDS.search(names(k)[-1]) and k not in clock]
        if clock:
            report["clock"][rel] = clock
        if seconds:
            report["seconds"][rel] = seconds
    return report


def differing(a: dict[str, str], b: dict[str, str]) -> list[str]:
    """Files whose md5 differs between two runs, or that only one run wrote."""
    return sorted(p for p in set(a) | set(b) if a.get(p) != b.get(p))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python tests/determinism_probe.py")
    parser.add_argument("root", type=Path, nargs="?", help="a project folder after dvc repro")
    parser.add_argument("--json", type=Path, help="also write the whole report here")
    parser.add_argument("--diff", type=Path, nargs=2, metavar="REPORT", help="two reports")
    args = parser.parse_args(argv)
    if args.diff:
        a, b = (json.loads(p.read_text())["files"] for p in args.diff)
        sys.stdout.write("".join(f"{p}\n" for p in differing(a, b)))
        return 0
    if args.root is None:
        parser.error("give a project folder, or --diff A B")
    report = probe(args.root)
    if args.json:
        args.json.write_text(json.dumps(report, indent=1) + "\n")
    sys.stdout.write(f"{len(report['files'])} output files; absent: {report['absent']}\n")
    parts = [("wall-clock fields", "clock"), ("`*_s` fields", "seconds"), ("host facts", "host")]
    for title, part in parts:
        sys.stdout.write(f"\n{title} ({len(report[part])} files):\n")
        for rel, found in report[part].items():
            sys.stdout.write(f"  {rel}: {', '.join(found[:8])}{' ...' * (len(found) > 8)}\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
