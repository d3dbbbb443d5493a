"""Out-of-fold traces: what stage `crossfit_eval` scores and the policy search reads.

Every training attempt of a cross-fit has one probability trace from the fold model that
never saw it (the fold models and their plan are stage `crossfit`'s export,
`preempt.data.folds`); together they are `analysis.select.Traces` (one row per stride-1
window from the rule's start) plus each attempt's fold. The file is one `.npz` of plain
arrays and a JSON header (`np.load(allow_pickle=False)`: no pickle), so the choosing and
calibrating code can read it without importing the training.
"""

from __future__ import annotations

import io as stdio
import json
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from preempt import io
from preempt.analysis.select import Traces
from preempt.data.folds import FoldPlan
from preempt.data.store import Store
from preempt.detect.confusion import durations, sample_times
from preempt.detect.ensemble import fold_scorers
from preempt.detect.offline import start_indices, stream_traces
from preempt.detect.rule import DecisionRule

#: the arrays of a Traces, in the file under the same names
TRACE_ARRAYS = ("probs", "step_time_s", "offsets", "success", "duration_s", "attempt_ids")
FORMAT = "preempt-oof-traces/1"


@dataclass(frozen=True)
class OutOfFold:
    """Out-of-fold traces, each attempt's fold (n,) and the header (model, folds, seed...)."""

    traces: Traces
    fold: np.ndarray
    header: dict[str, Any]

    def __post_init__(self) -> None:
        if self.fold.shape != (self.traces.n,):
            raise ValueError("one fold per attempt")


def concat(parts: list[Traces]) -> Traces:
    """The attempts of `parts`, one after another."""
    lengths = np.concatenate([p.lengths for p in parts])
    return Traces(
        probs=np.concatenate([p.probs for p in parts]).reshape(-1, 2),
        step_time_s=np.concatenate([p.step_time_s for p in parts]),
        offsets=np.concatenate([[0], np.cumsum(lengths)]).astype(np.int64),
        success=np.concatenate([p.success for p in parts]),
        duration_s=np.concatenate([p.duration_s for p in parts]),
        attempt_ids=np.concatenate([p.attempt_ids for p in parts]),
    )


def held_out_traces(
    store: Store, ids: np.ndarray, scorer: Any, rule: DecisionRule, time_source: str, dt: float
) -> Traces:
    """`scorer`'s traces of attempts `ids` from the rule's start: each window's
    probabilities and decision time (`preempt.analysis.zoo.build_traces`' convention;
    not imported from there, so this module does not depend on the zoo's policies)."""
    ids = np.asarray(ids, dtype=np.int64)
    starts = start_indices(store, ids, rule)
    probs, offsets = stream_traces(store, ids, scorer, starts)
    owner = np.repeat(np.arange(ids.size), np.diff(offsets))
    last = starts[owner] + rule.window - 1 + np.arange(owner.size) - offsets[owner]
    return Traces(
        probs=probs,
        step_time_s=sample_times(store, ids[owner], last, time_source, dt),
        offsets=offsets.astype(np.int64),
        success=store.attempts.loc[ids, "success"].to_numpy(dtype=bool),
        duration_s=durations(store, ids, time_source, dt),
        attempt_ids=ids,
    )


def score(
    store: Store,
    models_dir: str | Path,
    plan: FoldPlan,
    rule: DecisionRule,
    time_source: str,
    dt: float,
    model: str,
) -> OutOfFold:
    """Each fold's held-out attempts scored by that fold's exported model, in the plan's
    (ascending) attempt order."""
    scorers = fold_scorers(models_dir, plan.k)
    parts = [
        held_out_traces(store, plan.held_ids(f), s, rule, time_source, dt)
        for f, s in enumerate(scorers)
    ]
    traces = concat(parts)
    traces = traces.subset(np.argsort(traces.attempt_ids, kind="stable"))
    if not np.array_equal(traces.attempt_ids, plan.attempt_ids):
        raise ValueError(f"{models_dir}: the folds do not cover the plan's attempts")
    header = {"model": model, "folds": plan.k, "seed": plan.seed}
    return OutOfFold(traces=traces, fold=plan.fold, header=header)


def save(path: str | Path, oof: OutOfFold) -> None:
    """Write `oof` atomically (byte-reproducible: fixed member order, no timestamps)."""
    arrays = {name: getattr(oof.traces, name) for name in TRACE_ARRAYS}
    arrays["fold"] = oof.fold
    header = {"format": FORMAT, **oof.header}
    arrays["header"] = np.frombuffer(json.dumps(header, sort_keys=True).encode(), dtype=np.uint8)
    buffer = stdio.BytesIO()
    with zipfile.ZipFile(buffer, "w", zipfile.ZIP_DEFLATED) as archive:
        for name, array in arrays.items():  # np.savez stamps the time: not reproducible
            info = zipfile.ZipInfo(f"{name}.npy", date_time=(1980, 1, 1, 0, 0, 0))
            info.compress_type = zipfile.ZIP_DEFLATED
            with archive.open(info, "w") as member:
                np.lib.format.write_array(member, np.asanyarray(array), allow_pickle=False)
    with io.atomic_path(Path(path)) as tmp:
        tmp.write_bytes(buffer.getvalue())


def load(path: str | Path) -> OutOfFold:
    """The out-of-fold traces `save` wrote (ValueError naming the file if it is not one)."""
    path = Path(path)
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {k: data[k] for k in (*TRACE_ARRAYS, "fold", "header")}
    except (OSError, KeyError, ValueError) as err:
        raise ValueError(f"{path}: not an out-of-fold traces file ({err})") from err
    header = json.loads(arrays.pop("header").tobytes().decode())
    if header.get("format") != FORMAT:
        raise ValueError(f"{path}: format {header.get('format')!r}, expected {FORMAT}")
    fold = arrays.pop("fold").astype(np.int64)
    traces = Traces(**arrays)
    return OutOfFold(traces=traces, fold=fold, header=header)
