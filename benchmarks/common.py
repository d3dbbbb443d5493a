"""Shared helpers for benchmarks: a timer and the entry format of results.json."""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any


def best_of(fn: Callable[[], Any], repeat: int = 3) -> float:
    """Best wall time of `repeat` calls, in seconds (the least disturbed measurement)."""
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def entry(
    name: str, value: float, unit: str, baseline: float | None = None, ratio: float | None = None
) -> dict[str, Any]:
    """One row of benchmarks/results.json: `ratio` is baseline over value for timings."""
    return {"name": name, "value": value, "unit": unit, "baseline": baseline, "ratio": ratio}
