"""Plain words for the names the configuration uses: models, arms, rules, calibrators.

Why one module: a reader sees "paper's FCN" or "θ 0.90 from contact" on a figure and the
same words in `results.md`, never `paper_fcn` or `+0 samples`. Figures and the report
import these names; a name missing here prints as itself (with underscores as spaces),
so a new zoo model still draws.
"""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType
from typing import Any

#: zoo model (conf/model) -> its printed name
MODEL_NAMES: Mapping[str, str] = MappingProxyType(
    {
        "paper_fcn": "paper's FCN",
        "khanna_fcn": "Khanna & Narayan FCN",
        "gru": "GRU",
        "transformer": "transformer",
        "minirocket": "MiniRocket + ridge",
    }
)
#: how a cross-fitted model is deployed (`NAME@DEPLOYED`, preempt.analysis.zoo)
DEPLOYED_NAMES: Mapping[str, str] = MappingProxyType(
    {"single": "one model", "ensemble": "fold ensemble", "refit": "refit on all folds"}
)
#: the parts of an ablation arm's name (`<model>_<sampling>`, conf/ablation/arm)
ARM_MODELS: Mapping[str, str] = MappingProxyType(
    {"paper": "paper's FCN", "khanna": "Khanna & Narayan FCN"}
)
ARM_SAMPLING: Mapping[str, str] = MappingProxyType(
    {"stream": "stream segments", "windows": "random windows"}
)
#: calibration method (preempt.analysis.calibration) -> its printed name
CALIBRATOR_NAMES: Mapping[str, str] = MappingProxyType(
    {"identity": "raw", "temperature": "temperature", "platt": "Platt", "isotonic": "isotonic"}
)


def _plain(key: str) -> str:
    return key.replace("_", " ")


def model_name(key: str) -> str:
    """A zoo model's printed name; a cross-fitted `NAME@DEPLOYED` as `name, deployed`."""
    base, _, deployed = key.partition("@")
    printed = MODEL_NAMES.get(base, _plain(base))
    return f"{printed}, {DEPLOYED_NAMES.get(deployed, _plain(deployed))}" if deployed else printed


def arm_name(key: str, sep: str = ", ") -> str:
    """An ablation arm's printed name: 'paper_windows' -> "paper's FCN, random windows"."""
    model, _, sampling = key.partition("_")
    if model in ARM_MODELS and sampling in ARM_SAMPLING:
        return f"{ARM_MODELS[model]}{sep}{ARM_SAMPLING[sampling]}"
    return _plain(key)


def calibrator_name(key: str) -> str:
    """A calibration method's printed name ('identity' is the raw model)."""
    return CALIBRATOR_NAMES.get(key, _plain(key))


def rule_name(threshold: float | None, start_offset_samples: int, sample_period_s: float) -> str:
    """A threshold rule in words: 'θ 0.90 from contact', 'θ 0.79, 6.0 s after contact'."""
    head = "no threshold" if threshold is None else f"θ {threshold:.2f}"
    if start_offset_samples <= 0:
        return f"{head} from contact"
    return f"{head}, {start_offset_samples * sample_period_s:.1f} s after contact"


#: a stopping policy's horizon (preempt.analysis.stopping) -> its printed name
HORIZON_NAMES: Mapping[str, str] = MappingProxyType(
    {"any": "optimal stopping", "end": "end-of-attempt stopping"}
)


def policy_name(record: Mapping[str, Any]) -> str:
    """A zoo policy in words from its fitted record (metrics/zoo.json `policies.NAME`):
    'optimal stopping, isotonic-calibrated', 'time-varying threshold θ(t)'."""
    if record.get("kind") == "timed_threshold":
        return "time-varying threshold θ(t)"
    policy = record.get("policy") or {}
    words = [HORIZON_NAMES.get(str(policy.get("horizon")), "stopping rule")]
    calibrator = policy.get("calibrator")
    if isinstance(calibrator, Mapping):
        words.append(f"{calibrator_name(str(calibrator.get('method')))}-calibrated")
    # a calibrated variant commits on the raw scale (`commit_threshold_raw`)
    commit = policy.get("commit_threshold_raw", policy.get("commit_threshold"))
    if commit is not None:
        words.append(f"commits at P(success) ≥ {float(commit):.2f}")
    return ", ".join(words)


def decision_period_name(period: int, sample_period_s: float) -> str:
    """How often a model decides: 'decides every sample' or 'decides every 0.5 s'."""
    if period <= 1:
        return "decides every sample"
    return f"decides every {period * sample_period_s:g} s"
