"""Results rows of stage `sim_closed_loop`: the paper's validation, run in simulation.

Reads the closed loop's metrics (`metrics["sim_closed_loop"]`, the parsed
`metrics/sim/closed_loop.json`): measured makespans of both policies, Eq. 9 / Eq. 1 at
the simulated reactive attempts' rates and confusion matrix, the saving and the
detector's P_TN / P_FN. The paper has no such numbers (`paper` is None); a quantity the
run could not give (no success, say) is left out rather than shown as a blank.
"""

from __future__ import annotations

import math
from typing import Any

from preempt.report.rows import Fragment, Row

#: the metrics key this section reads (the report stage's `--input KEY=PATH`)
KEY = "sim_closed_loop"

#: (id, quantity, value, unit, note); value None: not measured in this run
Candidate = tuple[str, str, float | None, str, str]


def _makespans(m: dict[str, Any]) -> list[Candidate]:
    """The measured makespans, their saving and the Eq. 9 / Eq. 1 predictions."""
    r, p, pred = m["reactive"], m["preemptive"], m["predictions"]
    eq1 = pred["eq1"]
    return [
        (
            "sim_reactive_makespan_s",
            "Simulated reactive makespan (mean)",
            r["makespan"]["mean_s"],
            "s",
            f"{r['episodes']} simulated episodes; sum of attempt times to first success",
        ),
        (
            "sim_preemptive_makespan_s",
            "Simulated preemptive makespan (mean)",
            p["makespan"]["mean_s"],
            "s",
            f"{p['episodes']} simulated episodes with the detector trained on simulated data",
        ),
        (
            "sim_eq9_predicted_s",
            "Eq. 9 (derived, unit step) at the simulated reactive rates",
            pred.get("eq9_derived_step1_s"),  # absent without a success or a failure
            "s",
            "P_S, MTS, MTF of the simulated reactive attempts",
        ),
        (
            "sim_eq1_predicted_s",
            "Eq. 1 (derived, unit step) at the simulated confusion matrix",
            eq1["derived_step1_s"],
            "s",
            "the detector's TP..NCF, MTS, MTF, MTN on the simulated reactive attempts",
        ),
        (
            "sim_eq1_printed_s",
            "Eq. 1 as printed at the simulated confusion matrix",
            eq1["eq1_printed_s"],
            "s",
            "same inputs as sim_eq1_predicted_s",
        ),
        (
            "sim_makespan_saving_pct",
            "Simulated saving of preemption",
            m["saving_pct"],
            "%",
            "1 - preemptive / reactive mean makespan",
        ),
    ]


def _detector(m: dict[str, Any]) -> list[Candidate]:
    """The detector's joint rates of true and false negatives on the reactive attempts."""
    rates = m["reactive"]["confusion"]["rates"]
    return [
        (
            f"sim_detector_p_{cell}",
            f"Simulated P_{cell.upper()} (reactive attempts)",
            rates[cell],
            "fraction",
            "joint probability over attempts",
        )
        for cell in ("tn", "fn")
    ]


def fragment(metrics: dict[str, Any], params: dict[str, Any]) -> Fragment:
    """The rows this run measured (paper None: these are the simulation's own numbers)."""
    m = metrics[KEY]
    rows = [
        Row(id=i, quantity=q, paper=None, reproduced=float(v), unit=u, note=n)
        for i, q, v, u, n in (*_makespans(m), *_detector(m))
        if v is not None and math.isfinite(v)
    ]
    return Fragment(rows=rows)
