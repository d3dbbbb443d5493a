"""Builders shared by the whole suite (one module; test folders do not import each other)."""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import torch
import yaml

from preempt import config
from preempt.analysis import calibration, intervals, policies
from preempt.analysis.select import Traces, cv_folds
from preempt.data.contact import ContactRule
from preempt.data.fetch import Source, fetch
from preempt.data.preprocess import Settings, build_store
from preempt.data.store import Store
from preempt.data.synthetic import FOLDERS, make_dataset
from preempt.detect.scorer import TorchScorer, build_net
from preempt.paths import PROJECT_ROOT
from preempt.training.fit import export
from preempt.training.module import Detector

#: the zoo at CI size on a tiny store: zoo=ci, its own CI training, one thread, short steps
TINY_ZOO_OVERRIDES = [
    "zoo=ci",
    "train@zoo.train=ci",
    "zoo.train.threads=1",
    "zoo.train.segment=1024",
    "zoo.train.attempts_per_step=2",
    "zoo.train.trainer.limit_train_batches=2",
]


def project_params() -> dict[str, Any]:
    """A fresh copy of the committed composition, params.yaml."""
    return yaml.safe_load((PROJECT_ROOT / "params.yaml").read_text())


def merged(base: dict[str, Any], changes: dict[str, Any]) -> dict[str, Any]:
    """`base` with `changes` merged in, nested mappings key by key (neither is modified)."""
    out = copy.deepcopy(base)
    for key, value in changes.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = merged(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out


def params_file(directory: Path, changes: dict[str, Any]) -> Path:
    """Write the project's params with `changes` merged in to DIRECTORY/params.yaml."""
    path = directory / "params.yaml"
    path.write_text(yaml.safe_dump(merged(project_params(), changes), sort_keys=False))
    return path


# ---- stores and detectors (detector, analysis, zoo and model tests) -----------------

#: per-channel scale of raw F/T values (forces ~ N, torques ~ 0.1 N m): a fixed
#: normalisation, so the untrained networks see inputs of unit size
STD = np.array([2.0, 2.0, 5.0, 0.1, 0.1, 0.1], dtype=np.float32)
MEAN = np.array([0.0, 0.0, -5.0, 0.0, 0.0, 0.0], dtype=np.float32)


def tiny_store(
    n_per_experiment: dict[str, int] | None = None, seed: int = 0, min_len: int = 400
) -> Store:
    """A valid `Store` of short attempts: failures carry a 2 Hz T_z oscillation after contact.

    Experiments alternate success/failure; `contact_index` is 20-40 samples in, and every
    attempt has a few dozen stride-1 windows of 350 after contact.
    """
    n_per_experiment = n_per_experiment or {"training": 16, "reactive": 4}
    rng = np.random.default_rng(seed)
    rows: list[dict[str, Any]] = []
    fts = []
    for exp, n in n_per_experiment.items():
        for k in range(n):
            length = int(rng.integers(min_len, min_len + 80))
            contact = int(rng.integers(20, 40))
            success = k % 2 == 0
            ft = rng.normal(0.0, 0.3, size=(length, 6)).astype(np.float32)
            ft[contact:, 2] -= 5.0
            if not success:
                t = np.arange(length - contact) * 0.02
                ft[contact:, 5] += 1.5 * np.sin(2 * np.pi * 2.0 * t)
            fts.append(ft)
            rows.append(
                {
                    "experiment": exp,
                    "file": f"{exp}/{k}.csv",
                    "start_time": pd.Timestamp("2022-09-09", tz="UTC") + pd.Timedelta(minutes=k),
                    "n_samples": length,
                    "duration_s": (length - 1) * 0.02,
                    "success": success,
                    "contact_index": contact,
                    "contact_time_s": contact * 0.02,
                }
            )
    ft = np.concatenate(fts)
    lengths = np.array([r["n_samples"] for r in rows])
    offsets = np.concatenate([[0], np.cumsum(lengths)]).astype(np.int64)
    t = np.concatenate([np.arange(n) * 0.02 for n in lengths])
    return Store(
        attempts=pd.DataFrame(rows),
        ft=ft,
        t=t,
        detector=np.full((len(ft), 2), np.nan, dtype=np.float32),
        offsets=offsets,
    )


def confident_scorer(net: dict[str, Any], seed: int, scale: float = 10.0) -> TorchScorer:
    """A seeded random network made confident (output layer x scale, no bias), so it
    crosses a 0.9 threshold at varying steps, Pos for some seeds and Neg for others."""
    model = build_net(net, seed)
    with torch.no_grad():
        model.out.weight.mul_(scale)
        model.out.bias.zero_()
    return TorchScorer(model, MEAN, STD)


def synthetic_detect_store(directory: Path) -> Store:
    """A synthetic dataset (training, reactive, preemptive with a recorded detector),
    preprocessed as the pipeline does."""
    labels = {
        "training": (0, 1, 1, 0),
        "reactive": (0, 1, 1, 0, 0, 1, 0, 1),
        "preemptive": (0, 0, 1, 1, 0, 1),
    }
    ds = make_dataset(directory, labels=labels, seed=3)
    return build_store(ds.tree, Settings(experiments=dict(FOLDERS), contact=ContactRule()))


def real_detect_store(mirror: Path, directory: Path) -> Store:
    """The reactive and preemptive experiments of the real data, from the mirror."""
    p = config.load_params(PROJECT_ROOT / "params.yaml")
    source = Source.from_params(p["data"]["source"])
    source = Source(**{**source.__dict__, "manifest": PROJECT_ROOT / source.manifest})
    raw = directory / "raw"
    fetch(source, raw, mirror)
    exps = {k: v for k, v in p["data"]["experiments"].items() if k in ("reactive", "preemptive")}
    return build_store(raw, Settings(experiments=exps, contact=ContactRule.from_params(p["data"])))


class _Lit:
    """What `preempt.training.fit.export` asks of a trained module: `detector()`."""

    def __init__(self, model: torch.nn.Module) -> None:
        self.model = model

    def detector(self) -> torch.nn.Module:
        return Detector(self.model, torch.from_numpy(MEAN), torch.from_numpy(STD)).eval()


def export_confident(params: dict[str, Any], seed: int, out: Path) -> Path:
    """`confident_scorer(params' net, seed)` exported into `out` as `preempt train` does."""
    export(_Lit(confident_scorer(params["model"]["net"], seed).model), params, out)
    return out


# ---- policies on synthetic traces (analysis.policies and analysis.days tests) ----------

POLICY_RAW = {"horizon": "any", "commit": True}
POLICY_CAL = {"horizon": "any", "commit": True, "calibrated": True}
POLICY_CFG: dict[str, Any] = {
    "stopping": {"stop_commit": POLICY_RAW, "stop_commit_cal": POLICY_CAL},
    "calibration": {"method": "temperature", "weighting": "attempt"},
    "restart_cost_s": 0.0,
    "fixed_point": {"iterations": 30, "tolerance_s": 1e-6},
    "timed_threshold": {
        "edges_s": [20.0],
        "thresholds": {"start": 0.5, "stop": 0.9, "step": 0.1, "extra": []},
        "rounds": 1,
    },
}


def policy_traces(rng: np.random.Generator, n: int, scale: float) -> Traces:
    """Successes end after 15-25 s, failures after 50-70 s; one window per second from
    5 s; P(failure) = sigmoid(scale z), z ~ N(+-0.4, 1): over-confident for scale > 1."""
    success = rng.random(n) < 0.5
    duration = np.where(success, rng.uniform(15, 25, n), rng.uniform(50, 70, n)).round()
    lengths = (duration - 5).astype(np.int64)
    z = np.concatenate(
        [rng.normal(-0.4 if s else 0.4, 1.0, k) for s, k in zip(success, lengths, strict=True)]
    )
    p = calibration.sigmoid(scale * z)
    return Traces(
        probs=np.column_stack([1 - p, p]),
        step_time_s=np.concatenate([5.0 + np.arange(k) for k in lengths]),
        offsets=np.concatenate([[0], np.cumsum(lengths)]).astype(np.int64),
        success=success,
        duration_s=duration,
        attempt_ids=np.arange(n),
    )


def policy_context(val: Traces, ver: Traces, folds: int = 3) -> policies.Context:
    """The training durations are the training traces' own attempts (as in the zoo)."""
    return policies.Context(
        val=val,
        ver=ver,
        fold=cv_folds(val.success, folds, 0),
        train_ids=val.attempt_ids,
        train_success=val.success,
        train_duration_s=val.duration_s,
        commit_threshold=0.9,
        dt_s=1.0,
        weights=intervals.weights(np.arange(ver.n), 50, 0),
        confidence=0.95,
    )


# ---- hand-written metrics of stage zoo (report and figure tests) ---------------------

ZOO_COUNTS = {"tp": 3, "fn": 1, "tn": 2, "fp": 0, "ncs": 1, "ncf": 1}


def zoo_rule(threshold: float, offset: int, val: float | None, ver: float) -> dict[str, Any]:
    return {
        "threshold": threshold,
        "start_offset_samples": offset,
        "training_validation": {"eq1": {"derived_step1_s": val}},
        "verification": {
            "eq1": {"derived_step1_s": ver, "eq1_printed_s": ver - 1.0},
            "counts": ZOO_COUNTS,
            "mtn_s": 12.5,
            "mtp_s": 20.0,
        },
    }


def zoo_entry(name: str, period: int, paper_val: float, cv: float) -> dict[str, Any]:
    return {
        "model": name,
        "decision_period": period,
        "paper_rule": zoo_rule(0.9, 0, paper_val, 70.0),
        "cv_rule": {**zoo_rule(0.97, 50, 60.0, 65.0), "cv_makespan_s": cv},
    }


def zoo_metrics() -> dict[str, Any]:
    models = {
        "paper_fcn": zoo_entry("paper_fcn", 1, 72.0, 61.0),
        "gru": zoo_entry("gru", 50, 80.0, 75.0),
    }
    best = {
        "model": "paper_fcn",
        "rule": "cv",
        "threshold": 0.97,
        "start_offset_samples": 50,
        "decision_period": 1,
        "training_score_s": 61.0,
        "verification_eq1_s": 65.0,
    }
    return {
        "reference": "paper_fcn",
        "selection": {"validation_attempts": 50, "folds": 5},
        "measured_preemptive_s": 83.4037,
        "best": best,
        "models": models,
    }


ZOO_DAYS = {"2022-09-13": (70.0, 60.0, 85.0), "2022-09-16": (90.0, 75.0, None)}


def day_verdict(value: float, lo: float, hi: float | None, vs: float) -> dict[str, Any]:
    def part(v: float, ci: list[float | None]) -> dict[str, Any]:
        return {"value_s": v, "ci_s": ci, "undefined_replicates": 0}

    return {
        "attempts": 30,
        "eq1": part(value, [lo, hi]),
        "replay": part(value, [lo, hi]),
        "vs_paper_rule": {"eq1": part(vs, [vs - 3, vs + 3]), "replay": part(vs, [vs - 3, vs + 3])},
    }


def zoo_metrics_with_days() -> dict[str, Any]:
    m = zoo_metrics()
    for entry in m["models"].values():
        for key, vs in (("paper_rule", 0.0), ("cv_rule", -2.0)):
            per_day = {d: day_verdict(v, lo, hi, vs) for d, (v, lo, hi) in ZOO_DAYS.items()}
            pooled = day_verdict(75.0, 65.0, 85.0, vs)
            del pooled["attempts"]
            entry[key]["verification_intervals"] = {**pooled, "per_day": per_day}
    m["recording_days"] = {
        "definition": "calendar date of the attempt's start time in the lab's local time",
        "lab_utc_offset_h": -6.0,
        "training": {"2022-09-09": 250},
        "verification": {"2022-09-13": 30, "2022-09-16": 30},
        "days_since_training": {"2022-09-13": 4, "2022-09-16": 7},
    }
    m["best_vs_paper_rule_per_day"] = {
        "reference": {"model": "paper_fcn", "rule": "paper"},
        "days": {"2022-09-13": day_verdict(-4.0, -9.0, 1.0, 0.0)},  # its eq1 part is the diff
    }
    summary = {"value_s": 61.0, "ci_s": [55.0, 67.0], "undefined_replicates": 0}
    m["best_training_vs_verification"] = {
        "model": "paper_fcn",
        "rule": "cv",
        "training": {"eq1": summary},
        "verification": {"eq1": {**summary, "value_s": 65.0, "ci_s": [58.0, 74.0]}},
        "difference": {"eq1": {**summary, "value_s": 4.0, "ci_s": [-5.0, 13.0]}},
    }
    return m
