"""Run one attempt: tick the tree at a fixed period of robot time until it ends.

The loop is tick, then `robot.advance(period)`: the first tick (at the attempt's start
time) issues the first command, and every later tick sees the world one period on. The
attempt ends on the tick where the top-level parallel stops RUNNING:

- "success": the insertion process succeeded ("At Z" held in some iteration);
- "preempted": the classification process said "Neg" under the preemptive policy;
- "failure": the insertion failed (N failed iterations, no contact, a fault, or the
  robot-clock timeout).

The caller (a simulator's episode loop, or a real cell) decides what follows: the paper
restarts after a failure or a preemption until the first success (an episode).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
import pandas as pd
from py_trees.common import Status

from preempt.bt.robot import Classifier, Decision, Robot
from preempt.bt.tree import Policy, PreemptiveTree, TwistInsertParams, build_tree
from preempt.columns import FT_COLUMNS

__all__ = ["DEFAULT_PERIOD_S", "AttemptRecord", "Outcome", "run_attempt", "run_tree"]

#: The paper's robot logged F/T at about 50 Hz (20 ms between dataset rows).
DEFAULT_PERIOD_S = 0.02

Outcome = Literal["success", "failure", "preempted"]


@dataclass
class AttemptRecord:
    """What one attempt did: its outcome, its times and the per-tick log.

    Times are robot (simulation) seconds. `decision`/`decision_time` are the classifier's
    first verdict (None if it gave none): with the outcome they give the confusion-matrix
    cell (TP, FN, TN, FP, NCS, NCF) of the attempt. `samples` holds the Recorder columns
    (see `Recorder.arrays`); `events` lists (t, node, status) for every leaf that
    finished, in tick order.
    """

    outcome: Outcome
    reason: str
    policy: Policy
    start_time: float
    end_time: float
    iterations: int
    contact_time: float | None
    decision: Decision | None
    decision_time: float | None
    samples: dict[str, np.ndarray]
    events: list[tuple[float, str, str]] = field(default_factory=list)

    @property
    def duration_s(self) -> float:
        """End minus start, robot seconds."""
        return self.end_time - self.start_time

    @property
    def success(self) -> bool:
        return self.outcome == "success"

    @property
    def label(self) -> int:
        """The dataset's label: 1 for a successful attempt, else 0."""
        return int(self.success)

    def frame(self) -> pd.DataFrame:
        """The per-tick log in the dataset's column order.

        Timestamp (robot seconds), F_x..T_z, label, then the detector output as two
        columns p_success, p_failure (NaN before the classifier's first output; the
        dataset writes "(-50.0, -50.0)" there), plus decision (0 none, 1 Pos, -1 Neg).
        """
        s = self.samples
        data: dict[str, np.ndarray] = {"Timestamp": s["t"]}
        data.update({name: s["wrench"][:, i] for i, name in enumerate(FT_COLUMNS)})
        data["label"] = np.full(len(s["t"]), self.label, dtype=np.int8)
        data["p_success"] = s["detector"][:, 0]
        data["p_failure"] = s["detector"][:, 1]
        data["decision"] = s["decision"]
        return pd.DataFrame(data)


def run_tree(
    tree: PreemptiveTree, robot: Robot, period_s: float = DEFAULT_PERIOD_S
) -> AttemptRecord:
    """Tick `tree` every `period_s` of robot time until it ends; return the record."""
    if not (math.isfinite(period_s) and period_s > 0):
        raise ValueError(f"period_s must be a finite number > 0, got {period_s}")
    start = robot.now()
    # the insertion timeout bounds the attempt; the cap only catches a stuck clock
    max_ticks = math.ceil(tree.insertion.duration / period_s) + 10
    for _ in range(max_ticks):
        now = robot.now()
        status = tree.tick()
        if status is not Status.RUNNING:
            break
        robot.advance(period_s)
        if not robot.now() > now:
            raise RuntimeError(f"the robot's clock did not advance past {now} s after advance()")
    else:
        raise RuntimeError(f"attempt did not end within {max_ticks} ticks of {period_s} s")
    end = robot.now()
    events = tree.events

    classification = tree.classification
    # success is the low-entropy terminal signal: if the part seated on the very tick a
    # Neg arrived, the attempt succeeded (the parallel itself fails on any failed child)
    if tree.insertion.status is Status.SUCCESS:
        outcome: Outcome = "success"
        reason = "seated"
    elif classification.preempted:
        outcome, reason = "preempted", "classifier Neg"
    else:
        outcome = "failure"
        if tree.insertion.timed_out:
            reason = "timeout"
        elif tree.loop.status is Status.FAILURE:
            reason = f"{tree.loop.failures} failed iterations"
        else:
            failed = [e for e in events if e[2] == Status.FAILURE.value]
            reason = f"{failed[-1][1]} failed" if failed else "failed"
    contact = next(
        (t for t, name, st in events if name == tree.descend.name and st == "SUCCESS"), None
    )
    return AttemptRecord(
        outcome=outcome,
        reason=reason,
        policy=tree.policy,
        start_time=start,
        end_time=end,
        iterations=tree.loop.iterations,
        contact_time=contact,
        decision=classification.first_decision,
        decision_time=classification.first_decision_time,
        samples=tree.recorder.arrays(),
        events=list(events),
    )


def run_attempt(
    robot: Robot,
    classifier: Classifier,
    params: TwistInsertParams | None = None,
    policy: Policy = "preemptive",
    period_s: float = DEFAULT_PERIOD_S,
) -> AttemptRecord:
    """Build the tree, run one attempt at `period_s` (50 Hz by default), clean up."""
    tree = build_tree(robot, classifier, params, policy)
    try:
        return run_tree(tree, robot, period_s)
    finally:
        tree.close()
