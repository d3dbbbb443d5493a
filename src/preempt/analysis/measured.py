"""The measured makespans that the predictions are compared with, and JSON-safe metrics.

Stages detect and zoo set their predictions against stage experiment_stats' measured
means (its metrics JSON, parsed; None where the file is absent: the comparison is then
left out, not failed). Metrics are written with `json_safe`: a non-finite float (an
undefined makespan) becomes null.
"""

from __future__ import annotations

import json
import logging
from pathlib import Path
from typing import Any

log = logging.getLogger(__name__)


def read_stats(path: Path) -> dict[str, Any] | None:
    """experiment_stats' metrics JSON, parsed; None (and a warning) where it is absent."""
    if not path.is_file():
        log.warning("%s not found: no comparison with the measured makespans", path)
        return None
    try:
        return json.loads(path.read_text())
    except ValueError as err:
        raise ValueError(f"{path}: not a JSON file of stage experiment_stats: {err}") from err


def measured_preemptive(stats: dict[str, Any] | None, source: str) -> float | None:
    """The measured preemptive makespan (s), None without stats; `source` names the file
    in the error a malformed one raises."""
    if stats is None:
        return None
    try:
        value = stats["preemptive"]["makespan_mean_s"]
    except (KeyError, TypeError) as err:
        raise ValueError(
            f"{source}: expected preemptive.makespan_mean_s (stage experiment_stats): {err}"
        ) from err
    return float(value)


def measured_makespans(stats: dict[str, Any] | None) -> dict[str, Any]:
    """experiment_stats' measured means and bootstrap intervals, as far as present."""
    if stats is None:
        return {}
    out: dict[str, Any] = {}
    for exp in ("reactive", "preemptive"):
        block = stats.get(exp) or {}
        if "makespan_mean_s" in block:
            out[f"{exp}_s"] = float(block["makespan_mean_s"])
        if "makespan_mean_ci_s" in block:
            out[f"{exp}_ci_s"] = [float(x) for x in block["makespan_mean_ci_s"]]
    if "conventions" in stats:
        out["conventions"] = stats["conventions"]
    return out
