"""Your own classifier's makespan-optimal rule, from a file of per-attempt score traces.

The scores file (docs/formats.md, `examples/scores.csv`) is a CSV with a header and the
columns `attempt` (an id), `time_s` (seconds from the attempt's start at which the score
was emitted), `score` (the classifier's P(failure), in [0, 1]) and `outcome` (`success`
or `failure`, the same on every row of an attempt); `duration_s` (the attempt's whole
duration, the same on each of its rows) is optional and defaults to the attempt's last
`time_s`. Rows of an attempt are in time order.

The rule is the zoo's (`preempt.analysis.select`): abort when the score exceeds θ
(the class with the larger probability, P(failure) = score against 1 - score, above θ),
from the δ-th row of the attempt on. θ and δ are chosen by K-fold cross-validation of
Eq. 1 (derived chain, unit step); the final rule is the minimiser on all attempts, and
its honest prediction is Eq. 1 on the pooled out-of-fold decisions. The interval is a
percentile bootstrap of those out-of-fold decisions over attempts (the selection itself
is not redone per resample); the reactive baseline (Eq. 9, derived, unit step) comes
from the same attempts and resamples, so the saving's interval is paired.

Example:
  traces, ids = read_scores(Path("examples/scores.csv"))
  choice = choose_rule(traces, DEFAULT_THRESHOLDS, np.array([0]), folds=5, seed=0)
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from preempt import tables
from preempt.analysis.select import (
    Grid,
    Selection,
    Traces,
    cross_validate,
    crossing_grid,
    cv_folds,
    grid_makespan,
)
from preempt.detect.rule import NEG, NONE, POS
from preempt.errors import UserError
from preempt.makespan.formulas import PAPER_STEP_S, reactive_array
from preempt.readers import InputFileError

#: The columns of a scores file: required, then optional.
REQUIRED_COLUMNS = ("attempt", "time_s", "score", "outcome")
OPTIONAL_COLUMNS = ("duration_s",)
OUTCOME_VALUES = ("success", "failure")
#: The default thresholds: 0.50 to 0.99 by 0.01, then 0.995 and 0.999.
DEFAULT_THRESHOLDS = np.round(np.concatenate([np.arange(0.50, 0.995, 0.01), [0.995, 0.999]]), 6)
#: Bootstrap resamples of the attempts, by default.
DEFAULT_BOOTSTRAP = 1000
#: The most rows a scores file may hold (about 100 MB of CSV).
MAX_ROWS = 5_000_000


class ScoresError(UserError, ValueError):
    """A scores file that is not in the documented format (names the file and the fix)."""


def read_scores(path: Path) -> tuple[Traces, list[str]]:
    """The traces of a scores file and the attempt ids in their order (module doc).

    Read through `preempt.tables`: a regular file only, header checked before any row,
    no compression inferred from the name.
    """
    try:
        table = tables.table(
            path,
            "a scores file (docs/formats.md)",
            dtype={"attempt": str, "outcome": str},
            nrows=MAX_ROWS + 1,
        )
    except InputFileError as err:
        raise ScoresError(str(err)) from None
    return traces_from_table(table, str(path))


def traces_from_table(table: pd.DataFrame, source: str) -> tuple[Traces, list[str]]:
    """`read_scores` on a parsed table; every problem names `source` and the column."""
    missing = [c for c in REQUIRED_COLUMNS if c not in table.columns]
    unknown = [c for c in table.columns if c not in REQUIRED_COLUMNS + OPTIONAL_COLUMNS]
    if missing or unknown:
        raise ScoresError(
            f"{source}: columns {missing} missing, {unknown} unknown; a scores file has the "
            f"header {','.join(REQUIRED_COLUMNS)}[,{','.join(OPTIONAL_COLUMNS)}] (docs/formats.md)"
        )
    if table.empty or len(table) > MAX_ROWS:
        raise ScoresError(f"{source}: needs 1 to {MAX_ROWS} rows, has {len(table)}")
    if table["attempt"].isna().any():
        raise ScoresError(f"{source}: row {_first(table['attempt'].isna())}: attempt is empty")
    numbers = {c: _numeric(table, c, source) for c in ("time_s", "score", *_present(table))}
    score, time_s = numbers["score"], numbers["time_s"]
    _check(source, "score", score, (score >= 0) & (score <= 1), "a probability in [0, 1]")
    _check(source, "time_s", time_s, time_s >= 0, "a time >= 0 s")
    outcome = table["outcome"].str.strip().str.lower()
    _check(source, "outcome", table["outcome"], outcome.isin(OUTCOME_VALUES), "success or failure")
    ids = pd.unique(table["attempt"])
    order = pd.Categorical(table["attempt"], categories=ids)
    codes = np.asarray(order.codes)
    if not (np.diff(codes) >= 0).all():
        raise ScoresError(
            f"{source}: row {_first(np.diff(codes, prepend=0) < 0)}: an attempt's rows must be "
            "contiguous (all rows of one attempt, then the next)"
        )
    starts = np.flatnonzero(np.diff(codes, prepend=-1) != 0)
    offsets = np.append(starts, len(table)).astype(np.int64)
    same = np.repeat(np.arange(len(ids)), np.diff(offsets))
    back = np.diff(time_s.to_numpy(), prepend=-np.inf) < 0
    back[starts] = False
    if back.any():
        raise ScoresError(f"{source}: row {_first(back)}: time_s goes back within an attempt")
    success = _per_attempt(source, "outcome", outcome.to_numpy() == "success", same, offsets)
    if "duration_s" in numbers:
        duration = _per_attempt(
            source, "duration_s", numbers["duration_s"].to_numpy(), same, offsets
        )
    else:
        duration = time_s.to_numpy()[offsets[1:] - 1]
    if (duration < time_s.to_numpy()[offsets[1:] - 1]).any():
        raise ScoresError(f"{source}: duration_s is shorter than the attempt's last time_s")
    traces = Traces(
        probs=np.column_stack([1.0 - score.to_numpy(), score.to_numpy()]),
        step_time_s=time_s.to_numpy(dtype=np.float64),
        offsets=offsets,
        success=success.astype(bool),
        duration_s=duration.astype(np.float64),
        attempt_ids=np.arange(len(ids), dtype=np.int64),
    )
    return traces, [str(i) for i in ids]


def _present(table: pd.DataFrame) -> list[str]:
    return [c for c in OPTIONAL_COLUMNS if c in table.columns]


def _first(mask: Any) -> int:
    """The 1-based line of the first True row (line 1 is the header)."""
    return int(np.argmax(np.asarray(mask))) + 2


def _numeric(table: pd.DataFrame, column: str, source: str) -> pd.Series:
    values = pd.to_numeric(table[column], errors="coerce")
    _check(source, column, table[column], values.notna() & np.isfinite(values), "a number")
    return values.astype(np.float64)


def _check(source: str, column: str, raw: pd.Series, ok: Any, what: str) -> None:
    bad = ~np.asarray(ok, dtype=bool)
    if bad.any():
        row = int(np.argmax(bad))
        value = raw.iloc[row]
        shown = repr(value) if isinstance(value, str) else str(value)
        raise ScoresError(f"{source}: line {row + 2}: {column} = {shown}: must be {what}")


def _per_attempt(
    source: str, column: str, values: np.ndarray, attempt: np.ndarray, offsets: np.ndarray
) -> np.ndarray:
    """One value per attempt, refused where an attempt's rows disagree."""
    first = values[offsets[:-1]]
    differ = values != first[attempt]
    if differ.any():
        raise ScoresError(
            f"{source}: line {_first(differ)}: {column} differs between rows of one attempt"
        )
    return first


@dataclass(frozen=True)
class RuleChoice:
    """The chosen rule, its predicted makespan with an interval, and the reactive baseline."""

    selection: Selection
    grid: Grid
    attempts: int
    folds: int
    reactive_s: float
    interval_mass: float
    cv_interval_s: tuple[float, float]
    saving_s: float
    saving_interval_s: tuple[float, float]
    oof_code: np.ndarray
    oof_time_s: np.ndarray

    @property
    def preempt(self) -> bool:
        """Recommend the rule only when the whole saving interval is above 0."""
        return self.saving_interval_s[0] > 0

    def counts(self, traces: Traces) -> dict[str, Any]:
        """The out-of-fold decisions as a counts file of `preempt makespan observed/decide`."""
        s, code = traces.success, self.oof_code
        neg = code == NEG
        if not neg.any():
            raise ScoresError("the chosen rule never aborts: there is no MTN to write")
        counts = {
            "tp": int(((code == POS) & s).sum()),
            "fn": int((neg & s).sum()),
            "tn": int((neg & ~s).sum()),
            "fp": int(((code == POS) & ~s).sum()),
            "ncs": int(((code == NONE) & s).sum()),
            "ncf": int(((code == NONE) & ~s).sum()),
        }
        times = {"mts_s": _mean(traces.duration_s[s]), "mtf_s": _mean(traces.duration_s[~s])}
        times["mtn_s"] = _mean(self.oof_time_s[neg])
        return {"counts": counts, "times": times}

    def as_dict(self) -> dict[str, Any]:
        return {
            "rule": {
                "threshold": self.selection.threshold,
                "start_offset_rows": self.selection.start_offset_samples,
            },
            "attempts": self.attempts,
            "folds": self.folds,
            "predicted_makespan_s": self.selection.cv_makespan_s,
            "interval_mass": self.interval_mass,
            "predicted_interval_s": list(self.cv_interval_s),
            "in_sample_makespan_s": self.selection.makespan_s,
            "reactive_s": self.reactive_s,
            "saving_s": self.saving_s,
            "saving_interval_s": list(self.saving_interval_s),
            "preempt": self.preempt,
            "fold_rules": self.selection.fold_rules,
        }


def _mean(values: np.ndarray) -> dict[str, Any]:
    if values.size == 0:
        raise ScoresError("no attempt of one outcome: the counts file needs MTS and MTF")
    return {"mean": float(values.mean()), "n": int(values.size)}


def out_of_fold(
    grid: Grid, sel: Selection, success: np.ndarray, folds: int, seed: int
) -> tuple[np.ndarray, np.ndarray]:
    """Each attempt's decision (code, time) under the rule its fold's training chose."""
    fold = cv_folds(success, folds, seed)
    code = np.zeros(success.size, dtype=np.int8)
    time_s = np.full(success.size, np.nan)
    for f, rule in enumerate(sel.fold_rules):
        d = int(np.flatnonzero(grid.start_offsets == rule["start_offset_samples"])[0])
        t = int(np.flatnonzero(grid.thresholds == rule["threshold"])[0])
        held = fold == f
        code[held], time_s[held] = grid.code[d, t, held], grid.time_s[d, t, held]
    return code, time_s


def reactive_step1(success: np.ndarray, duration_s: np.ndarray, weight: np.ndarray) -> float:
    """Eq. 9 (derived, unit step) from the weighted attempts; inf without a success."""
    ws, wf = weight * success, weight * ~success
    if ws.sum() == 0:
        return math.inf
    p = ws.sum() / weight.sum()
    mtf = float(duration_s @ wf / wf.sum()) if wf.sum() else 0.0
    return float(reactive_array(p, duration_s @ ws / ws.sum(), mtf, PAPER_STEP_S))


def choose_rule(
    traces: Traces,
    thresholds: np.ndarray,
    start_offsets: np.ndarray,
    *,
    folds: int,
    seed: int,
    bootstrap: int = DEFAULT_BOOTSTRAP,
    mass: float = 0.95,
) -> RuleChoice:
    """The CV choice of (θ, δ), its out-of-fold makespan, bootstrap intervals (module doc)."""
    s, dur = traces.success, traces.duration_s
    if s.all() or not s.any():
        raise ScoresError("the scores need attempts of both outcomes (success and failure)")
    try:
        grid = crossing_grid(traces, thresholds, start_offsets)
        sel = cross_validate(grid, s, dur, folds, seed)
    except ValueError as err:  # folds beyond the attempts
        raise ScoresError(str(err)) from err
    if sel.cv_makespan_s is None:
        raise ScoresError(
            "the cross-validated makespan is undefined: Eq. 1 on the out-of-fold decisions is "
            "not finite (typically no held-out success runs to completion under its fold's "
            "rule); try higher --thresholds, later --start-offsets or more attempts"
        )
    code, time_s = out_of_fold(grid, sel, s, folds, seed)
    ones = np.ones(s.size)
    reactive = reactive_step1(s, dur, ones)
    rng = np.random.default_rng(seed)
    draws = np.empty((bootstrap, 2))
    for b in range(bootstrap):
        w = np.bincount(rng.integers(0, s.size, s.size), minlength=s.size).astype(np.float64)
        draws[b, 0] = grid_makespan(code[None], time_s[None], s, dur, w)[0]
        draws[b, 1] = reactive_step1(s, dur, w)
    tail = 100 * (1 - mass) / 2
    finite = np.isfinite(draws).all(axis=1)
    if not finite.any():
        raise ScoresError(
            "no bootstrap resample of the attempts gives a finite makespan (each lacks a "
            "completed success); give more attempts of both outcomes"
        )
    kept = draws[finite]
    lo, hi = np.percentile(kept[:, 0], [tail, 100 - tail])
    saving = kept[:, 1] - kept[:, 0]
    slo, shi = np.percentile(saving, [tail, 100 - tail])
    cv = sel.cv_makespan_s
    return RuleChoice(
        selection=sel,
        grid=grid,
        attempts=traces.n,
        folds=folds,
        reactive_s=reactive,
        interval_mass=mass,
        cv_interval_s=(float(lo), float(hi)),
        saving_s=reactive - cv,
        saving_interval_s=(float(slo), float(shi)),
        oof_code=code,
        oof_time_s=time_s,
    )
