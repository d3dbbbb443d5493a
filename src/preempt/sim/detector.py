"""The simulator's classifier slot filled with a trained detector, one per worker process.

Why a factory: a fork pool's workers each need their own `OnlineDetector` (it keeps
per-attempt state), and a model file path with the decision and contact rules pickles
where a loaded network may not. Stage `collect --policy preemptive --model M` and the
closed loop (`preempt.sim.closed_loop`) both build their episodes' detectors here.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from preempt.data.contact import ContactRule
from preempt.detect.incremental import make_stepper
from preempt.detect.online import OnlineDetector
from preempt.detect.rule import DecisionRule
from preempt.detect.scorer import load_scorer

__all__ = ["DetectorFactory"]


@dataclass(frozen=True)
class DetectorFactory:
    """Builds one `OnlineDetector` per process from a model file (picklable)."""

    model_path: Path
    rule: DecisionRule
    contact: ContactRule

    @classmethod
    def from_params(cls, model_path: Path, params: dict[str, Any]) -> DetectorFactory:
        rule = DecisionRule.from_params(params["detect"], window=int(params["data"]["window"]))
        return cls(Path(model_path), rule, ContactRule.from_params(params["data"]))

    def __call__(self) -> OnlineDetector:
        return OnlineDetector(make_stepper(load_scorer(self.model_path)), self.rule, self.contact)
