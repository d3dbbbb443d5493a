"""Your own classifier's makespan-optimal rule, from a file of per-attempt score traces.

The scores file (docs/formats.md, `examples/scores.csv`) is a CSV with a header and the
columns `attempt` (an id), `time_s` (seconds from the attempt's start at which the score
was emitted), `score` (the classifier's P(failure), in [0, 1]) and `outcome` (`success`
or `failure`, the same on every row of an attempt); `duration_s` (the attempt's whole
duration, the same on each of its rows) is optional and defaults to the attempt's last
`time_s`; `session` (any text: a recording day, a run id; the same on each row of an
attempt) is optional. Rows of an attempt are in time order.

The rule is the zoo's (`preempt.analysis.select`): abort when the score exceeds θ
(the class with the larger probability, P(failure) = score against 1 - score, above θ),
from the δ-th row of the attempt on. θ and δ are chosen by K-fold cross-validation of
Eq. 1 (derived chain, unit step); the final rule is the minimiser on all attempts, and
its honest prediction is Eq. 1 on the pooled out-of-fold decisions. Without sessions the
folds are the zoo's (seeded, stratified by outcome). With two or more sessions a fold is
made of whole sessions (one per fold when there are at most K, else the sessions dealt
into K folds, seeded), so each attempt is decided by a rule chosen without its session:
a choice made on some recording conditions is judged on others, which is what a user
deploying it on a later day meets; each session's own out-of-fold Eq. 1 and their spread
are reported with the pooled value. The interval is a percentile bootstrap of the
out-of-fold decisions (`bootstrap_weights`; the selection itself is not redone per
resample); the reactive baseline (Eq. 9, derived, unit step) comes from the same
attempts and resamples, so the saving's interval is paired.

Example:
  scores = read_scores(Path("examples/scores_sessions.csv"))
  choice = choose_rule(scores.traces, DEFAULT_THRESHOLDS, np.array([0]), folds=5, seed=0,
                       session=scores.session)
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
    cross_validate_on,
    crossing_grid,
    cv_folds,
    grid_makespan,
)
from preempt.detect.rule import NEG, NONE, POS
from preempt.errors import UserError
from preempt.makespan.formulas import PAPER_STEP_S, reactive_array
from preempt.readers import InputFileError, cut, quote

#: the most characters of session names a message quotes (each name is cut too)
SESSIONS_CHARS = 120

#: The columns of a scores file: required, then optional.
REQUIRED_COLUMNS = ("attempt", "time_s", "score", "outcome")
OPTIONAL_COLUMNS = ("duration_s", "session")
#: The optional columns that hold numbers.
NUMERIC_OPTIONAL = ("duration_s",)
OUTCOME_VALUES = ("success", "failure")
#: The default thresholds: 0.50 to 0.99 by 0.01, then 0.995 and 0.999.
DEFAULT_THRESHOLDS = np.round(np.concatenate([np.arange(0.50, 0.995, 0.01), [0.995, 0.999]]), 6)
#: Bootstrap resamples of the attempts, by default.
DEFAULT_BOOTSTRAP = 1000
#: The most rows a scores file may hold (about 100 MB of CSV).
MAX_ROWS = 5_000_000
#: Where this project measured how far a one-day choice over-promised on later days.
GAP_ROW = "train_cv_vs_verification_gap_s"
GAP_REPORT = "paper_figures/results.md"


class ScoresError(UserError, ValueError):
    """A scores file that is not in the documented format (names the file and the fix)."""


@dataclass(frozen=True)
class Scores:
    """A scores file read: the traces, the attempt ids in their order, and each attempt's
    session (None without a `session` column)."""

    traces: Traces
    ids: list[str]
    session: np.ndarray | None


def read_scores(path: Path) -> Scores:
    """The traces, attempt ids and sessions of a scores file (module doc).

    Read through `preempt.tables`: a regular file only, header checked before any row,
    no compression inferred from the name.
    """
    try:
        table = tables.table(
            path,
            "a scores file (docs/formats.md)",
            dtype={"attempt": str, "outcome": str, "session": str},
            nrows=MAX_ROWS + 1,
        )
    except InputFileError as err:
        raise ScoresError(str(err)) from None
    return traces_from_table(table, str(path))


def traces_from_table(table: pd.DataFrame, source: str) -> Scores:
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
    session = _sessions(table, source, same, offsets) if "session" in table.columns else None
    return Scores(traces, [str(i) for i in ids], session)


def _sessions(
    table: pd.DataFrame, source: str, attempt: np.ndarray, offsets: np.ndarray
) -> np.ndarray:
    """Each attempt's session (text, spaces around it dropped), refused where one is empty
    or an attempt's rows disagree (one attempt recorded in two sessions is a typo)."""
    raw = table["session"]
    text = raw.astype(str).str.strip()
    empty = raw.isna() | (text == "")
    if empty.any():
        raise ScoresError(
            f"{source}: line {_first(empty)}: session is empty; give every row its "
            "attempt's session (any text, e.g. the recording date), or leave the column out"
        )
    return _per_attempt(
        source, "session", text.to_numpy(dtype=object), attempt, offsets,
        fix="; give every row of an attempt the session of its first row",
    ).astype(str)  # fmt: skip


def _present(table: pd.DataFrame) -> list[str]:
    return [c for c in NUMERIC_OPTIONAL if c in table.columns]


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
    source: str,
    column: str,
    values: np.ndarray,
    attempt: np.ndarray,
    offsets: np.ndarray,
    fix: str = "",
) -> np.ndarray:
    """One value per attempt, refused where an attempt's rows disagree."""
    first = values[offsets[:-1]]
    differ = values != first[attempt]
    if differ.any():
        raise ScoresError(
            f"{source}: line {_first(differ)}: {column} differs between rows of one attempt" + fix
        )
    return first


@dataclass(frozen=True)
class Folds:
    """The cross-validation's fold per attempt and how it was made.

    `session` (n,) holds each attempt's session code (0 for all without sessions) and
    `names` the sessions in order of first appearance (empty without a `session` column).
    """

    fold: np.ndarray
    count: int
    session: np.ndarray
    names: tuple[str, ...]

    @property
    def by_session(self) -> bool:
        return len(self.names) >= 2

    def describe(self) -> str:
        """The CV in words, for the output and the plot's title."""
        if not self.by_session:
            return f"{self.count}-fold CV"
        if self.count == len(self.names):
            return f"leave-one-session-out CV over {self.count} sessions"
        return f"CV over {len(self.names)} sessions in {self.count} folds"


def make_folds(success: np.ndarray, session: np.ndarray | None, folds: int, seed: int) -> Folds:
    """The folds: the zoo's stratified ones with fewer than two sessions, else whole
    sessions (leave-one-session-out, fold g holding the g-th session, when they number at
    most `folds`; else the sessions permuted under `seed` and dealt round-robin into
    `folds` folds)."""
    s = np.asarray(success, dtype=bool)
    if session is None:
        code, names = np.zeros(s.size, dtype=np.int64), ()
    else:
        codes, uniques = pd.factorize(np.asarray(session, dtype=object), sort=False)
        code, names = codes.astype(np.int64), tuple(str(u) for u in uniques)
    if len(names) < 2:
        try:
            fold = cv_folds(s, folds, seed)
        except ValueError as err:  # folds beyond the attempts
            raise ScoresError(str(err)) from err
        return Folds(fold, folds, code, names)
    if len(names) <= folds:  # leave one session out, in the file's order of sessions
        return Folds(code, len(names), code, names)
    of_session = np.empty(len(names), dtype=np.int64)
    deal = np.random.default_rng(seed).permutation(len(names))
    of_session[deal] = np.arange(len(names)) % folds
    return Folds(of_session[code], folds, code, names)


def cross_validate_folds(
    grid: Grid, success: np.ndarray, duration_s: np.ndarray, folds: Folds
) -> tuple[Selection, np.ndarray, np.ndarray]:
    """`select.cross_validate_on` on `folds`, refused where the sessions outside a fold hold
    no success (no rule could be chosen without that fold)."""
    s = np.asarray(success, dtype=bool)
    for f in range(folds.count):
        held = folds.fold == f
        if folds.by_session and not (s & ~held).any():
            names = (cut(folds.names[g]) for g in np.unique(folds.session[held]))
            out = cut(", ".join(names), SESSIONS_CHARS)
            raise ScoresError(
                f"the sessions other than {out} hold no success, so no rule can be chosen "
                "without them; record successes in more sessions, or drop the session column"
            )
    return cross_validate_on(grid, s, duration_s, folds.fold, folds.count)


def _finite(x: float) -> float | None:
    return float(x) if np.isfinite(x) else None


@dataclass(frozen=True)
class SessionResult:
    """One session's out-of-fold Eq. 1 (its own counts and mean times) and reactive Eq. 9."""

    name: str
    attempts: int
    successes: int
    fold: int
    rule: dict[str, float]
    makespan_s: float | None
    reactive_s: float | None

    def as_dict(self) -> dict[str, Any]:
        return {
            "session": self.name,
            "attempts": self.attempts,
            "successes": self.successes,
            "fold": self.fold,
            "rule": {
                "threshold": self.rule["threshold"],
                "start_offset_rows": self.rule["start_offset_samples"],
            },
            "makespan_s": self.makespan_s,
            "reactive_s": self.reactive_s,
        }


def per_session(
    folds: Folds,
    sel: Selection,
    code: np.ndarray,
    time_s: np.ndarray,
    success: np.ndarray,
    duration_s: np.ndarray,
) -> tuple[SessionResult, ...]:
    """Each session's out-of-fold makespan: Eq. 1 on its attempts' pooled out-of-fold
    decisions, as the pooled value is on all attempts (None where undefined)."""
    out = []
    for g, name in enumerate(folds.names):  # a handful of sessions; each call vectorised
        mask = folds.session == g
        w = mask.astype(np.float64)
        value = grid_makespan(code[None], time_s[None], success, duration_s, w)[0]
        f = int(folds.fold[np.argmax(mask)])
        out.append(
            SessionResult(
                name=name,
                attempts=int(mask.sum()),
                successes=int((mask & success).sum()),
                fold=f,
                rule=sel.fold_rules[f],
                makespan_s=_finite(value),
                reactive_s=_finite(reactive_step1(success, duration_s, w)),
            )
        )
    return tuple(out)


def spread(sessions: tuple[SessionResult, ...]) -> dict[str, Any]:
    """Min, max and SD (n - 1) of the sessions' out-of-fold makespans that are defined."""
    values = np.array([r.makespan_s for r in sessions if r.makespan_s is not None])
    if values.size == 0:
        return {"min": None, "max": None, "sd": None, "defined_sessions": 0}
    sd = float(values.std(ddof=1)) if values.size >= 2 else None
    return {
        "min": float(values.min()),
        "max": float(values.max()),
        "sd": sd,
        "defined_sessions": int(values.size),
    }


def caveat(folds: Folds) -> str:
    """What the interval covers, in sentences: a user reads it as a promise for later runs."""
    if folds.by_session:
        return (
            "The interval resamples attempts within each session, so it covers these "
            "sessions, not a new one; expect a new session to differ by about the spread "
            "between sessions."
        )
    which = (
        f"Every attempt is of session {quote(folds.names[0])}"
        if folds.names
        else "Without a session column the attempts count as one session"
    )
    return (
        f"{which}: the interval holds within that session only (attempts recorded under "
        "the same conditions); a later session may differ by more than the interval. In this "
        "project's own data the training day's cross-validated makespan was too optimistic "
        f"for later days ({GAP_REPORT}, row {GAP_ROW}); give a session column over several "
        "sessions to measure it (docs/formats.md)."
    )


@dataclass(frozen=True)
class RuleChoice:
    """The chosen rule, its predicted makespan with an interval, and the reactive baseline.

    `sessions` is None with fewer than two sessions (`cv_folds.names` says which one)."""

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
    cv_folds: Folds
    sessions: tuple[SessionResult, ...] | None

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
        f = self.cv_folds
        return {
            "rule": {
                "threshold": self.selection.threshold,
                "start_offset_rows": self.selection.start_offset_samples,
            },
            "attempts": self.attempts,
            "folds": self.folds,
            "cross_validation": f.describe(),
            "sessions": len(f.names),
            "predicted_makespan_s": self.selection.cv_makespan_s,
            "interval_mass": self.interval_mass,
            "predicted_interval_s": list(self.cv_interval_s),
            "bootstrap": "attempts within each session" if f.by_session else "attempts",
            "in_sample_makespan_s": self.selection.makespan_s,
            "reactive_s": self.reactive_s,
            "saving_s": self.saving_s,
            "saving_interval_s": list(self.saving_interval_s),
            "preempt": self.preempt,
            "fold_rules": self.selection.fold_rules,
            "per_session": None if self.sessions is None else [r.as_dict() for r in self.sessions],
            "between_sessions_s": None if self.sessions is None else spread(self.sessions),
            "caveat": caveat(f),
        }


def _mean(values: np.ndarray) -> dict[str, Any]:
    if values.size == 0:
        raise ScoresError("no attempt of one outcome: the counts file needs MTS and MTF")
    return {"mean": float(values.mean()), "n": int(values.size)}


def reactive_step1(success: np.ndarray, duration_s: np.ndarray, weight: np.ndarray) -> float:
    """Eq. 9 (derived, unit step) from the weighted attempts; inf without a success."""
    ws, wf = weight * success, weight * ~success
    if ws.sum() == 0:
        return math.inf
    p = ws.sum() / weight.sum()
    mtf = float(duration_s @ wf / wf.sum()) if wf.sum() else 0.0
    return float(reactive_array(p, duration_s @ ws / ws.sum(), mtf, PAPER_STEP_S))


def bootstrap_weights(session: np.ndarray, draws: int, seed: int) -> np.ndarray:
    """(draws, n) attempt weights: each session's attempts resampled with replacement
    within that session (one session: the plain bootstrap over attempts).

    Within sessions, not over sessions: with the few sessions a user records (two or
    three days), a bootstrap of whole sessions has a handful of distinct resamples, and
    its percentiles say little. Keeping each session's share fixed makes the interval
    the sampling error of these sessions' attempts; how much a new session differs is
    shown apart, by the per-session out-of-fold makespans and their spread.
    """
    rng = np.random.default_rng(seed)
    n = session.size
    weights = np.zeros((draws, n))
    rows = np.arange(draws)[:, None] * n
    for g in np.unique(session):  # sessions in code order: deterministic under the seed
        members = np.flatnonzero(session == g)
        picks = members[rng.integers(0, members.size, (draws, members.size))]
        weights += np.bincount((rows + picks).ravel(), minlength=draws * n).reshape(draws, n)
    return weights


def choose_rule(
    traces: Traces,
    thresholds: np.ndarray,
    start_offsets: np.ndarray,
    *,
    folds: int,
    seed: int,
    bootstrap: int = DEFAULT_BOOTSTRAP,
    mass: float = 0.95,
    session: np.ndarray | None = None,
) -> RuleChoice:
    """The CV choice of (θ, δ), its out-of-fold makespan, bootstrap intervals and, with
    two or more sessions in `session` (one label per attempt), per-session values."""
    s, dur = traces.success, traces.duration_s
    if s.all() or not s.any():
        raise ScoresError("the scores need attempts of both outcomes (success and failure)")
    split = make_folds(s, session, folds, seed)
    try:
        grid = crossing_grid(traces, thresholds, start_offsets)
    except ValueError as err:
        raise ScoresError(str(err)) from err
    sel, code, time_s = cross_validate_folds(grid, s, dur, split)
    if sel.cv_makespan_s is None:
        raise ScoresError(
            "the cross-validated makespan is undefined: Eq. 1 on the out-of-fold decisions is "
            "not finite (typically no held-out success runs to completion under its fold's "
            "rule); try higher --thresholds, later --start-offsets or more attempts"
        )
    reactive = reactive_step1(s, dur, np.ones(s.size))
    weights = bootstrap_weights(split.session, bootstrap, seed)
    draws = np.empty((bootstrap, 2))
    for b, w in enumerate(weights):  # per resample; each Eq. 1 is vectorised over attempts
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
    sessions = per_session(split, sel, code, time_s, s, dur) if split.by_session else None
    return RuleChoice(
        selection=sel,
        grid=grid,
        attempts=traces.n,
        folds=split.count,
        reactive_s=reactive,
        interval_mass=mass,
        cv_interval_s=(float(lo), float(hi)),
        saving_s=reactive - cv,
        saving_interval_s=(float(slo), float(shi)),
        oof_code=code,
        oof_time_s=time_s,
        cv_folds=split,
        sessions=sessions,
    )
