"""Out-of-fold traces: the file stage `crossfit` writes and the policy search reads.

Every training attempt of a cross-fit has one probability trace from the fold model that
never saw it (`preempt.training.crossfit`); together they are `analysis.select.Traces`
(one row per stride-1 window from the rule's start) plus each attempt's fold. The file is
one `.npz` of plain arrays and a JSON header (`np.load(allow_pickle=False)`: no pickle),
so the choosing and calibrating code can read it without importing the training.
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
