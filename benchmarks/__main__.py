"""Run every `benchmarks/bench_*.py` and write `benchmarks/results.json`.

Each module exposes `run() -> list[dict]` (entries made by `benchmarks.common.entry`);
the pair in a ratio is always measured side by side in the same run. Pass module names
(e.g. `python -m benchmarks bench_makespan`) to run only those.
"""

from __future__ import annotations

import importlib
import json
import logging
import sys
from pathlib import Path

from preempt import io
from preempt import log as plog

log = logging.getLogger("benchmarks")
HERE = Path(__file__).parent


def main(argv: list[str]) -> int:
    plog.setup()
    names = argv or sorted(p.stem for p in HERE.glob("bench_*.py"))
    entries = []
    for name in names:
        log.info("running %s", name)
        module = importlib.import_module(f"benchmarks.{name}")
        for e in module.run():
            log.info("  %s = %.4g %s (ratio %s)", e["name"], e["value"], e["unit"], e["ratio"])
            entries.append(e)
    out = HERE / "results.json"
    io.write_json(out, entries)
    log.info("wrote %s", out)
    print(json.dumps(entries, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
