"""The online detector: one F/T sample in, the current state and decision out.

This is what a robot runs (it satisfies `preempt.bt.robot.Classifier`: `reset()`,
`push(sample) -> None | "Pos" | "Neg"`, `last_output`). Per sample it
1. watches for first contact with the same rule as preprocessing
   (`preempt.data.contact`: |Fz[i] - median(Fz[i-W:i])| > threshold from `min_index`),
   computed causally on a ring of the last W Fz values, so it finds the very index the
   store's `contact_index` holds;
2. from the rule's start sample (contact + offset) feeds a `Stepper` (the incremental
   FCN, or a full-window fallback), which gives P(success), P(failure) once a full
   window has been seen;
3. asks a `StepPolicy` about each new output: by default the paper's rule
   (`preempt.detect.rule.step_code` through `PaperRule`), or a makespan-optimal
   `preempt.analysis.stopping.StoppingPolicy` (docs/stopping.md), which also needs the
   output's time. The first decision is latched: `push` returns it from then on (the
   paper's rule decides once; the stopping policy's offline evaluation,
   `stopping.apply`, also keeps an attempt's first NEG or commit POS), while
   `last_output` keeps following the network, as the recorded detector column does.
   A stopping policy without `commit_threshold` never says POS, so it keeps re-checking
   a running success to the end, as offline.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from preempt.bt.robot import Decision
from preempt.data.contact import ContactRule
from preempt.detect.incremental import Stepper
from preempt.detect.rule import NONE, POS, DecisionRule, step_code


class StepPolicy(Protocol):
    """Decides one network output: POS, NEG or NONE (`preempt.detect.rule` codes).

    `t_s` is the output's decision time, s from the attempt's first sample by the sample
    count (decision 0016: (index + 1) x period), the offline traces' `step_time_s`.
    `preempt.analysis.stopping.StoppingPolicy` satisfies it structurally, so detect does
    not import analysis.
    """

    def decide(self, t_s: float, p_success: float, p_failure: float) -> int: ...


@dataclass(frozen=True)
class PaperRule:
    """The paper's fixed threshold as a `StepPolicy` (time plays no part)."""

    threshold: float
    inclusive: bool

    def decide(self, t_s: float, p_success: float, p_failure: float) -> int:
        return step_code(p_success, p_failure, self.threshold, self.inclusive)


class StreamingContact:
    """`preempt.data.contact.detect_contact`, one Fz sample at a time."""

    def __init__(self, rule: ContactRule | None = None) -> None:
        rule = rule or ContactRule()
        if rule.baseline_samples < 1:
            raise ValueError("contact.baseline_samples must be >= 1")
        self.rule = rule
        self.first = max(rule.min_index, rule.baseline_samples)
        self.reset()

    def reset(self) -> None:
        w = self.rule.baseline_samples
        self.buf = np.zeros(2 * w)
        self.pos = 0
        self.count = 0
        self.index = -1  # contact sample index, once found

    def push(self, fz: float) -> bool:
        """Feed Fz of the next sample; True exactly at the contact sample."""
        i = self.count
        self.count += 1
        if self.index >= 0:
            return False
        w = self.rule.baseline_samples
        hit = False
        if i >= self.first:
            baseline = np.median(self.buf[self.pos : self.pos + w])
            hit = bool(abs(float(fz) - baseline) > self.rule.threshold_n)
        self.buf[self.pos] = self.buf[self.pos + w] = fz
        self.pos = (self.pos + 1) % w
        if hit:
            self.index = i
        return hit


class OnlineDetector:
    """Streaming early-failure detector (a `preempt.bt.robot.Classifier`).

    `rule` says where the first window starts (and, without `policy`, what decides);
    `policy` replaces the paper's threshold, and then `sample_period_s` (params
    data.sample_period_s) times its outputs.

    Attributes after each push: `n_pushed`, `contact_index` (-1 until found),
    `start_index` (first sample of the first window, -1 until known), `decision`
    ("Pos", "Neg" or None), `decision_index` (sample index, -1 before a decision) and
    `decision_output` (the probabilities that decided).
    """

    def __init__(
        self,
        stepper: Stepper,
        rule: DecisionRule,
        contact: ContactRule | None = None,
        policy: StepPolicy | None = None,
        sample_period_s: float | None = None,
    ) -> None:
        if stepper.window != rule.window:
            raise ValueError(
                f"model window {stepper.window} != detect window {rule.window}; "
                "set detect.window (or data.window) to the model's"
            )
        if policy is not None and not (sample_period_s is not None and sample_period_s > 0):
            raise ValueError("a stopping policy needs sample_period_s > 0 to time its outputs")
        self.stepper = stepper
        self.rule = rule
        self.policy: StepPolicy = (
            PaperRule(rule.threshold, rule.inclusive) if policy is None else policy
        )
        self.sample_period_s = math.nan if sample_period_s is None else float(sample_period_s)
        self.contact = StreamingContact(contact)
        self.reset()

    def reset(self) -> None:
        self.stepper.reset()
        self.contact.reset()
        self.n_pushed = 0
        self.contact_index = -1
        self.start_index = self.rule.start_index(-1)
        self.decision: Decision | None = None
        self.decision_index = -1
        self.decision_output: tuple[float, float] | None = None
        self._output: tuple[float, float] | None = None

    @property
    def last_output(self) -> tuple[float, float] | None:
        return self._output

    def push(self, sample: np.ndarray) -> Decision | None:
        x = np.asarray(sample, dtype=np.float64)
        if x.shape != (6,):
            raise ValueError(f"push: a sample has shape (6,) F_x..T_z, got {x.shape}")
        i = self.n_pushed
        self.n_pushed += 1
        if self.contact_index < 0 and self.contact.push(x[2]):
            self.contact_index = i
            if self.rule.start == "contact":
                self.start_index = self.rule.start_index(i)
        if self.start_index < 0 or i < self.start_index:
            return self.decision
        probs = self.stepper.push(x)
        if probs is None:
            return self.decision
        self._output = (float(probs[0]), float(probs[1]))
        if self.decision is None:
            code = self.policy.decide((i + 1) * self.sample_period_s, *self._output)
            if code != NONE:
                self.decision = "Pos" if code == POS else "Neg"
                self.decision_index = i
                self.decision_output = self._output
        return self.decision

    def run(self, ft: np.ndarray) -> OnlineDetector:
        """Push every row of `ft` (n, 6) after a reset (tests, evaluation of the robot's view)."""
        self.reset()
        for row in np.asarray(ft):  # the robot's loop: one sample per 20 ms tick
            self.push(row)
        return self
