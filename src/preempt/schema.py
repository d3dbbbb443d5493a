"""The schema of the composed parameters: every key, its type, nothing else.

conf/ holds the values (and so every default, once); these dataclasses only say what
must be there and of which type, so a typo or a wrong type in conf/, an override or
`params.yaml` is one line naming the key, at compose time and when a stage starts,
instead of a traceback ten minutes into training. No field has a default: a key
missing from conf/ is an error, never a silent fallback. Groups whose shape varies by
option (`model.net`, `zoo.budgets`) are checked by the code that reads them
(`preempt.models.registry`, `preempt.sim.config`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from omegaconf import MISSING, DictConfig, OmegaConf
from omegaconf.errors import OmegaConfBaseException

from preempt.errors import UserError


class ConfigError(UserError, ValueError):
    """A parameter file is missing, malformed, lacks a key or has one of a wrong type."""


@dataclass
class Source:
    repo_url: str = MISSING
    commit: str = MISSING
    archive_url: str = MISSING
    manifest: str = MISSING
    timeout_s: float = MISSING
    skip: list[str] = MISSING


@dataclass
class Contact:
    baseline_samples: int = MISSING
    threshold_n: float = MISSING
    min_index: int = MISSING


@dataclass
class RecordedDetector:
    decision_threshold: float = MISSING


@dataclass
class Preprocess:
    workers: int = MISSING


@dataclass
class Data:
    name: str = MISSING
    source: Source = MISSING
    experiments: dict[str, str] = MISSING
    sample_period_s: float = MISSING
    window: int = MISSING
    contact: Contact = MISSING
    detector: RecordedDetector = MISSING
    preprocess: Preprocess = MISSING


@dataclass
class Stats:
    time_source: str = MISSING
    sd_ddof: int = MISSING
    bootstrap_resamples: int = MISSING
    confidence: float = MISSING


@dataclass
class Model:
    name: str = MISSING
    standardize: bool = MISSING
    train_stride: int = MISSING
    val_stride: int = MISSING
    net: dict[str, Any] = MISSING
    optimizer: Any = MISSING  # a mapping, or null for models not trained by SGD
    max_epochs: int | None = None  # optional caps, only some models set them
    decision_period: int | None = None


@dataclass
class Trainer:
    max_epochs: int = MISSING
    accelerator: str = MISSING
    devices: Any = MISSING  # an int or a list of device ids, as Lightning takes
    strategy: str = MISSING
    precision: str = MISSING
    log_every_n_steps: int = MISSING
    check_val_every_n_epoch: int = MISSING
    limit_train_batches: float | None = MISSING
    limit_val_batches: float | None = MISSING


@dataclass
class Train:
    name: str = MISSING
    experiment: str = MISSING
    val_fraction: float = MISSING
    sampling: str = MISSING
    segment: int | None = MISSING  # null: whole attempts per step
    attempts_per_step: int = MISSING
    batch_size: int = MISSING
    train_stride: int | None = MISSING
    val_stride: int | None = MISSING
    max_attempts: int | None = MISSING
    monitor: str = MISSING
    monitor_mode: str = MISSING
    early_stopping_patience: int | None = MISSING
    resume: bool = MISSING
    deterministic: bool = MISSING
    threads: int | None = MISSING
    trainer: Trainer = MISSING


@dataclass
class Replay:
    episodes: int = MISSING
    replicates: int = MISSING
    confidence: float = MISSING


@dataclass
class Detect:
    name: str = MISSING
    threshold: float = MISSING
    inclusive: bool = MISSING
    window: int = MISSING
    start: str = MISSING
    start_offset_samples: int = MISSING
    experiment: str = MISSING
    in_sample_experiment: str = MISSING
    recorded_experiment: str = MISSING
    replay: Replay = MISSING


@dataclass
class PredictorPlaceholder:
    """`makespan.predictor_placeholder`: an ASSUMED predictor (conditional rates, MTN)."""

    source: str = MISSING
    mtn_s: float = MISSING
    pos_given_success: float = MISSING
    neg_given_success: float = MISSING
    neg_given_failure: float = MISSING
    pos_given_failure: float = MISSING


@dataclass
class MakespanSweep:
    points: int = MISSING
    time_factor: float = MISSING
    parameters: list[str] = MISSING


@dataclass
class Makespan:
    step_s: float = MISSING
    seed: int = MISSING
    apply_validity: bool = MISSING
    simulate_episodes: int = MISSING
    predictor_placeholder: PredictorPlaceholder = MISSING
    sweep: MakespanSweep = MISSING


@dataclass
class Dataset:
    name: str = MISSING
    raw: str = MISSING
    preemptive_raw: str = MISSING
    store: str = MISSING


@dataclass
class Params:
    """The top level of params.yaml; each field is a conf/ group (or the global seed)."""

    seed: int = MISSING
    data: Data = MISSING
    stats: Stats = MISSING
    model: Model = MISSING
    train: Train = MISSING
    detect: Detect = MISSING
    zoo: dict[str, Any] = MISSING
    makespan: Makespan = MISSING
    sim: dict[str, Any] = MISSING
    figures: dict[str, Any] = MISSING
    dataset: Dataset = MISSING
    ablation: dict[str, Any] = MISSING


def _where(err: OmegaConfBaseException) -> str:
    key = getattr(err, "full_key", None)
    return f"{key}: " if key else ""


def validate(params: dict[str, Any], source: str) -> dict[str, Any]:
    """Return `params` unchanged if it fits `Params`; else a one-line `ConfigError`.

    The original mapping is returned, not OmegaConf's converted one, so that what a
    stage reads is exactly what params.yaml says.
    """
    schema = OmegaConf.structured(Params)
    try:
        merged = OmegaConf.merge(schema, params)
    except OmegaConfBaseException as err:
        reason = str(err).splitlines()[0]
        raise ConfigError(
            f"{source}: {_where(err)}{reason} (fix it in conf/ or the override)"
        ) from err
    missing = sorted(_missing(merged))
    if missing:
        raise ConfigError(f"{source}: missing key {missing[0]} (add it to conf/)")
    quoted = _quoted_scalars(params, OmegaConf.to_container(merged))
    if quoted:
        key, value = quoted[0]
        raise ConfigError(
            f"{source}: {key}: {value!r} is a string; write it unquoted (true, false, a number)"
        )
    return params


def _quoted_scalars(raw: Any, typed: Any, prefix: str = "") -> list[tuple[str, str]]:
    """(key, value) where the file has a string but the schema a bool or number.

    OmegaConf would convert "false" to False, but the stages read the file as written,
    where the string "false" is true: refuse it instead.
    """
    if not isinstance(raw, dict) or not isinstance(typed, dict):
        return []
    out = []
    for key, value in raw.items():
        dotted = f"{prefix}{key}"
        if isinstance(value, str) and isinstance(typed.get(key), bool | int | float):
            out.append((dotted, value))
        out += _quoted_scalars(value, typed.get(key), f"{dotted}.")
    return out


def _missing(cfg: DictConfig, prefix: str = "") -> list[str]:
    """Dotted keys still `???` after the merge: required but absent."""
    out = []
    for key in cfg:
        dotted = f"{prefix}{key}"
        if OmegaConf.is_missing(cfg, key):
            out.append(dotted)
        elif isinstance(cfg[key], DictConfig):
            out += _missing(cfg[key], f"{dotted}.")
    return out
