"""Run every `benchmarks/bench_*.py` and merge their entries into `benchmarks/results.json`.

Each module exposes `run(tiny: bool = False) -> list[dict]` (entries made by
`benchmarks.common.entry`); the pair in a ratio is always measured side by side in the
same run. Pass module names (e.g. `python -m benchmarks bench_makespan`) to run only
those: their entries replace the ones they wrote before (each row names its `bench`), the
other modules' rows stay. `--tiny` runs every code path at a toy size (the smoke test,
tests/test_benchmarks.py) and only prints: its numbers mean nothing.
"""

from __future__ import annotations

import importlib
import json
import logging
import sys
from pathlib import Path
from typing import Any

from preempt import io
from preempt import log as plog
from preempt.errors import UserError

log = logging.getLogger("benchmarks")
HERE = Path(__file__).parent
RESULTS = HERE / "results.json"


def names() -> list[str]:
    """Every benchmark module, by name."""
    return sorted(p.stem for p in HERE.glob("bench_*.py"))


def run_module(name: str, tiny: bool = False) -> list[dict[str, Any]]:
    """The entries of one benchmark module, each tagged with the module's name."""
    module = importlib.import_module(f"benchmarks.{name}")
    return [{**e, "bench": name} for e in module.run(tiny=tiny)]


def merged(old: list[dict[str, Any]], new: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """`old` without the rows of the modules just run (or of the names just measured),
    then `new`: a module that stopped writing an entry loses it."""
    ran = {e["bench"] for e in new}
    fresh = {e["name"] for e in new}
    kept = [e for e in old if e.get("bench") not in ran and e["name"] not in fresh]
    return kept + new


def main(argv: list[str]) -> int:
    plog.setup()
    tiny = "--tiny" in argv
    chosen = [a for a in argv if a != "--tiny"] or names()
    unknown = sorted(set(chosen) - set(names()))
    if unknown:
        raise UserError(f"benchmarks: no module {unknown[0]!r}; choose from {', '.join(names())}")
    entries = []
    for name in chosen:
        log.info("running %s%s", name, " (tiny)" if tiny else "")
        for e in run_module(name, tiny):
            log.info("  %s = %.4g %s (ratio %s)", e["name"], e["value"], e["unit"], e["ratio"])
            entries.append(e)
    print(json.dumps(entries, indent=2))
    if tiny:
        return 0
    old = json.loads(RESULTS.read_text()) if RESULTS.is_file() else []
    io.write_json(RESULTS, merged(old, entries))
    log.info("wrote %s", RESULTS)
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main(sys.argv[1:]))
    except UserError as err:  # an unknown module name: one line, exit 2
        log.error("%s", err)
        sys.exit(2)
