"""Results row of stage `sim_calibration`: the simulated failure rate at the paper's noise.

Reads the calibration summary (`metrics["sim_calibration"]`, the parsed
`metrics/sim/calibration.json`) and `params` (`sim.lateral_sd`, the noise the collected
attempts use). The row sets the simulated failure rate at that noise beside the paper's
training failure rate; it checks the chamfer's calibration, not the paper.
"""

from __future__ import annotations

from typing import Any

from preempt.paper import printed
from preempt.report.rows import Fragment, Row

#: the metrics key this section reads (the report stage's `--input KEY=PATH`)
KEY = "sim_calibration"


def fragment(metrics: dict[str, Any], params: dict[str, Any]) -> Fragment:
    """The failure-rate row at `sim.lateral_sd` (none when that level was not run)."""
    paper_sd_mm = float(params["sim"]["lateral_sd"]) * 1e3
    levels = metrics[KEY]["levels"]
    match = [lv for lv in levels if abs(lv["noise_sd_mm"] - paper_sd_mm) < 1e-9]
    if not match:
        return Fragment(rows=[])
    lv = match[0]
    row = Row(
        id="sim_failure_rate",
        quantity=f"Simulated failure rate, lateral noise N(0, {paper_sd_mm:g} mm)",
        paper=printed("training_failure_rate"),
        reproduced=1.0 - lv["success_rate"],
        unit="fraction",
        note=(
            f"{lv['attempts'] - lv['successes']}/{lv['attempts']} scripted attempts; "
            "the chamfer is calibrated for about half failing, so this checks the "
            "calibration, not the paper"
        ),
    )
    return Fragment(rows=[row])
