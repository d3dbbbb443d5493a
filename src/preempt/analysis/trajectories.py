"""The paper's three trajectories of classification over time, counted by a stated rule.

Results: "Classification of an insertion attempt over time seemed to follow 3 different
trajectories. Very often, the first window ... was already assigned a confidence over
the 0.90. Sometimes confidence would fluctuate several times between classes before
settling on the final determination. Least often, classification trends nearly
monotonically towards the final classification." The paper gives no counts and no rule,
so this module fixes one and applies it to any detector's probability trace (K, 2) =
[P(success), P(failure)] per output, NaN where the detector had not started:

- **immediate**: the first output already crosses the decision threshold;
- **fluctuating**: before its first crossing, the leading class changed at least
  `FLUCTUATING_SWITCHES` (2) times;
- **monotone**: it decided later, the leading class changing at most once (it moves
  towards its final class without reversing back);
- **undecided**: no output crossed the threshold before the attempt ended (NCS / NCF);
- **no output**: the detector never produced an output for the attempt.

The leading class changes with hysteresis, so that a 20 ms detector hovering at 0.5 does
not count as fluctuating: the lead passes to the other class only once that class's
probability reaches 0.5 + `SWITCH_MARGIN` (0.6). The first output's larger class leads
first (P(failure) on an exact tie is not a lead: success leads).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from preempt.detect.rule import NONE, first_crossing

#: the kinds, in the order the figure shows them
KINDS = ("immediate", "monotone", "fluctuating", "undecided", "no output")
#: the three the paper names (the others are not trajectories to a decision)
PAPER_KINDS = KINDS[:3]
#: leader changes (before the decision) that make a trajectory fluctuating
FLUCTUATING_SWITCHES = 2
#: the lead passes to the other class once its probability reaches 0.5 + this
SWITCH_MARGIN = 0.1

RULE_TEXT = (
    "immediate: the first output crosses the threshold; fluctuating: the leading class "
    f"changed ≥ {FLUCTUATING_SWITCHES} times before the decision; monotone: decided later "
    "with ≤ 1 change; undecided: never crossed (a class leads until the other reaches "
    f"{0.5 + SWITCH_MARGIN:g})"
)


@dataclass(frozen=True)
class Trajectory:
    """One attempt's trace, classified: its kind, leader changes and decision."""

    kind: str
    switches: int  # leader changes up to the decision (or the last output)
    first_step: int  # index of the first output in the trace (-1: none)
    decision_step: int  # index of the deciding output in the trace (-1: none)
    code: int  # POS, NEG or NONE


def leader_switches(probs: np.ndarray, margin: float = SWITCH_MARGIN) -> int:
    """How often the leading class changes along `probs` (K, 2), with hysteresis."""
    p = np.asarray(probs, dtype=np.float64).reshape(-1, 2)
    if p.shape[0] == 0:
        return 0
    lead = int(p[0, 1] > p[0, 0])  # 0: success leads, 1: failure leads
    switches = 0
    for row in p[1:]:
        if row[1 - lead] >= 0.5 + margin:
            lead = 1 - lead
            switches += 1
    return switches


def classify(
    probs: np.ndarray, threshold: float, inclusive: bool = False, margin: float = SWITCH_MARGIN
) -> Trajectory:
    """The kind of one attempt's trace (K, 2); rows with NaN are before the first output."""
    p = np.asarray(probs, dtype=np.float64).reshape(-1, 2)
    live = np.flatnonzero(~np.isnan(p).any(axis=1))
    if live.size == 0:
        return Trajectory("no output", 0, -1, -1, NONE)
    first = int(live[0])
    step, code = first_crossing(p[first:], threshold, inclusive)
    if step < 0:
        tail = p[first:]
        return Trajectory(
            "undecided", leader_switches(tail[~np.isnan(tail).any(axis=1)], margin), first, -1, NONE
        )
    before = p[first : first + step + 1]
    switches = leader_switches(before[~np.isnan(before).any(axis=1)], margin)
    if step == 0:
        kind = "immediate"
    elif switches >= FLUCTUATING_SWITCHES:
        kind = "fluctuating"
    else:
        kind = "monotone"
    return Trajectory(kind, switches, first, first + step, code)


def counts(kinds: list[str] | np.ndarray) -> dict[str, int]:
    """How many attempts of each kind (every kind present, zeros included)."""
    values = list(kinds)
    return {k: values.count(k) for k in KINDS}
