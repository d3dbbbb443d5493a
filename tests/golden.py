"""The golden byte check: every output hash of the CI-sized pipeline against a committed file.

`dvc repro` records the md5 of every output (a folder's `.dir` hash covers each file in
it) in the lock it writes, so the lock of the CI-sized run is the list to compare. The
committed golden file holds those hashes; `make golden` rewrites it (in the commit that
changes results), and `make test` fails naming each output whose bytes differ.

Outputs that are not yet a deterministic function of their deps (wall-clock fields,
Lightning checkpoints, Hydra job logs) are listed in the golden file with the reason, so
the check skips exactly them and nothing else; the pipeline split (issue 24) empties that
list by moving timings out of hashed outputs.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import yaml

GOLDEN = Path(__file__).with_name("golden_ci_outputs.json")


def lock_outputs(lock: Path) -> dict[str, str]:
    """Every output path of a dvc.lock with its md5 (a folder's hash ends in `.dir`)."""
    stages = yaml.safe_load(lock.read_text())["stages"]
    hashes: dict[str, str] = {}
    for stage in stages.values():
        for out in stage.get("outs", []):
            hashes[out["path"]] = out["md5"]
    return dict(sorted(hashes.items()))


def read_golden(path: Path = GOLDEN) -> dict[str, Any]:
    """The committed golden file: {"outputs": {path: md5}, "unhashed": {path: reason}}."""
    return json.loads(path.read_text())


def differences(actual: dict[str, str], golden: dict[str, Any]) -> list[str]:
    """One line per output whose hash differs from the golden file's, or that is new or gone."""
    expected: dict[str, str] = golden["outputs"]
    unhashed = set(golden["unhashed"])
    lines = []
    for path in sorted(set(actual) | set(expected) | unhashed):
        if path in unhashed:
            if path not in actual:
                lines.append(f"{path}: listed as unhashed, but the pipeline no longer writes it")
            continue
        if path not in expected:
            lines.append(f"{path}: a new output, not in the golden file")
        elif path not in actual:
            lines.append(f"{path}: in the golden file, but the pipeline did not write it")
        elif actual[path] != expected[path]:
            lines.append(f"{path}: md5 {actual[path]}, golden {expected[path]}")
    return lines


def write_golden(actual: dict[str, str], unhashed: dict[str, str], path: Path = GOLDEN) -> None:
    """Rewrite the golden file from a CI-sized run's output hashes, keeping `unhashed`."""
    outputs = {p: h for p, h in actual.items() if p not in unhashed}
    data = {"outputs": outputs, "unhashed": dict(sorted(unhashed.items()))}
    path.write_text(json.dumps(data, indent=1) + "\n")
