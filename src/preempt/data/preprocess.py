"""Stage `preprocess`: every attempt CSV of the fetched dataset -> the columnar store.

Files are parsed by `preempt.data.validate` (pyarrow, explicit types); any file not in
the format stops the stage with every `file:line: problem` found, because a silently
skipped attempt would change every statistic downstream. Per attempt the stage adds the
contact index (`preempt.data.contact`) and a summary of the recorded detector output;
the reconstruction of the detector itself is not done here.

Columns of `attempts` beyond the store contract:
`end_time`, `format` ("reactive": `-50` field; "preemptive": quoted detector field),
`contact_found`, `detector_first_index` / `detector_first_time_s` (first live output;
-1 / NaN if none), `detector_n_outputs` (rows with a live output),
`detector_decision` ("success", "failure" or "none": which probability first exceeds
`data.detector.decision_threshold`), `detector_decision_index` / `_time_s`.
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from tqdm import tqdm

from preempt.data.contact import ContactRule, detect_contact
from preempt.data.store import Store
from preempt.data.validate import (
    DEFAULT_LIMITS,
    Limits,
    ParsedAttempt,
    Problem,
    ValidationError,
    parse_file,
)

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class Settings:
    """What preprocessing reads from params (`data`)."""

    experiments: dict[str, str]
    contact: ContactRule
    decision_threshold: float = 0.9
    workers: int = 1
    #: what one file may cost to check (`preempt.data.validate`'s defaults; not params:
    #: they decide only whether a file is refused, never what the store holds)
    limits: Limits = DEFAULT_LIMITS

    @classmethod
    def from_params(cls, data: dict[str, Any]) -> Settings:
        return cls(
            experiments=dict(data["experiments"]),
            contact=ContactRule.from_params(data),
            decision_threshold=float(data["detector"]["decision_threshold"]),
            workers=int(data["preprocess"]["workers"]),
        )


def _roots(raw: str | Path | Sequence[str | Path]) -> list[Path]:
    """The dataset roots, in order, each once (one path or several)."""
    paths = [Path(raw)] if isinstance(raw, str | Path) else [Path(r) for r in raw]
    if not paths:
        raise ValueError("preprocess: no dataset root given")
    return list(dict.fromkeys(paths))


def list_attempt_files(
    raw: str | Path | Sequence[str | Path], experiments: dict[str, str]
) -> list[tuple[str, Path, Path]]:
    """(experiment key, path, its root) of every attempt CSV; anything unexpected is an error.

    Why several roots: a dataset may be assembled from more than one stage (the simulated
    one takes its preemptive experiment from a detector trained on its own training
    attempts). Each experiment folder must be under exactly one root.
    """
    roots = _roots(raw)
    problems: list[Problem] = []
    found: list[tuple[str, Path, Path]] = []
    for key, folder in experiments.items():
        holders = [root for root in roots if (root / folder).is_dir()]
        if len(holders) != 1:
            where = ", ".join(str(r) for r in roots)
            why = (
                "experiment folder missing under " + where
                if not holders
                else "experiment folder found under more than one root: "
                + ", ".join(str(r) for r in holders)
            )
            fix = "; run `preempt fetch` (or `preempt collect` for simulated data)"
            problems.append(
                Problem(
                    str(roots[0] / folder) if len(roots) == 1 else folder,
                    0,
                    why + (fix if not holders else ""),
                )
            )
            continue
        root = holders[0]
        directory = root / folder
        entries = sorted(directory.iterdir())
        for entry in entries:
            if entry.suffix == ".csv" and entry.is_file():
                found.append((key, entry, root))
            else:
                problems.append(Problem(str(entry), 0, "unexpected entry (not an attempt CSV)"))
        if not any(e.suffix == ".csv" for e in entries):
            problems.append(Problem(str(directory), 0, "no attempt CSV files"))
    if problems:
        raise ValidationError(problems)
    return found


def detector_summary(detector: np.ndarray, t: np.ndarray, threshold: float) -> dict[str, Any]:
    """First live output, number of live rows and first decision (P > threshold)."""
    live = ~np.isnan(detector[:, 0])
    first = int(np.argmax(live)) if live.any() else -1
    decided = live & ((detector[:, 0] > threshold) | (detector[:, 1] > threshold))
    decision_index = int(np.argmax(decided)) if decided.any() else -1
    if decision_index >= 0:
        decision = "success" if detector[decision_index, 0] > threshold else "failure"
    else:
        decision = "none"
    return {
        "detector_first_index": first,
        "detector_first_time_s": float(t[first]) if first >= 0 else np.nan,
        "detector_n_outputs": int(live.sum()),
        "detector_decision": decision,
        "detector_decision_index": decision_index,
        "detector_decision_time_s": float(t[decision_index]) if decision_index >= 0 else np.nan,
    }


def _process(
    job: tuple[str, Path, str, Settings],
) -> tuple[ParsedAttempt | None, list[Problem], dict[str, Any]]:
    """Parse one file and compute its per-attempt columns (runs in a worker)."""
    key, path, name, settings = job
    parsed, problems = parse_file(path, name, settings.limits)
    if parsed is None:
        return None, problems, {}
    t = (parsed.time_us - parsed.time_us[0]) / 1e6
    contact = detect_contact(parsed.ft[:, 2], settings.contact)
    row: dict[str, Any] = {
        "experiment": key,
        "file": name,
        "start_time": parsed.time_us[0],
        "end_time": parsed.time_us[-1],
        "n_samples": parsed.n_samples,
        "duration_s": float(t[-1]),
        "success": parsed.label == 1,
        "format": parsed.fmt,
        "contact_index": contact,
        "contact_time_s": float(t[contact]) if contact >= 0 else np.nan,
        "contact_found": contact >= 0,
    }
    row.update(detector_summary(parsed.detector, t, settings.decision_threshold))
    return parsed, [], row


def build_store(raw: str | Path | Sequence[str | Path], settings: Settings) -> Store:
    """Parse the dataset under the root(s) `raw` into a Store (ValidationError on bad input).

    An attempt's `file` is its path relative to its root, e.g. `Twist-Training/x.csv`.
    """
    files = list_attempt_files(raw, settings.experiments)
    jobs = [(key, path, path.relative_to(root).as_posix(), settings) for key, path, root in files]
    bar = {"desc": "preprocess", "unit": "file", "total": len(jobs)}
    if settings.workers > 1:
        with ProcessPoolExecutor(max_workers=settings.workers) as pool:
            results = list(tqdm(pool.map(_process, jobs, chunksize=16), **bar))
    else:
        results = [_process(job) for job in tqdm(jobs, **bar)]
    problems = [p for _, probs, _ in results for p in probs]
    if problems:
        raise ValidationError(problems)
    order = {key: k for k, key in enumerate(settings.experiments)}
    ranked = sorted(
        range(len(results)),
        key=lambda i: (order[results[i][2]["experiment"]], results[i][2]["start_time"]),
    )
    parsed = [results[i][0] for i in ranked]
    attempts = pd.DataFrame([results[i][2] for i in ranked])
    for column in ("start_time", "end_time"):
        attempts[column] = pd.to_datetime(attempts[column], unit="us", utc=True)
    attempts.index = pd.RangeIndex(len(attempts), name="attempt_id")
    offsets = np.zeros(len(parsed) + 1, dtype=np.int64)
    offsets[1:] = np.cumsum([p.n_samples for p in parsed])
    t = np.concatenate([(p.time_us - p.time_us[0]) / 1e6 for p in parsed])
    ft = np.concatenate([p.ft for p in parsed])
    detector = np.concatenate([p.detector for p in parsed])
    missing = int((~attempts["contact_found"]).sum())
    if missing:
        log.warning("%d attempts without a detected contact (contact_index = -1)", missing)
    return Store(attempts=attempts, ft=ft, t=t, detector=detector, offsets=offsets)
