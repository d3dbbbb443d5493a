"""One zoo model through the protocol: traces, rule selection, reactive verification.

1. Traces (every stride-1 window from the rule's start; a model with a decision period
   scores every k-th window and holds it, `preempt.detect.scorer.PeriodicScorer`) on the
   held-out validation split of the training experiment (the same seeded split the
   training used: `preempt.training.data.WindowDataModule` rebuilt from the model's
   parameters, so it cannot drift) and on the reactive verification set.
2. The rule: threshold and start offset chosen by K-fold cross-validation of Eq. 1's
   predicted makespan on the validation attempts (`preempt.analysis.select`), the final
   rule on all of them; the paper's rule (0.90, offset 0) beside it.
3. Each rule once on the verification set: confusion, MTS/MTF/MTN/MTP and Eq. 1
   (`preempt.makespan.measured.eq1_prediction`, as stage detect reports it, so the
   forms agree with results row `eq1_predicted_preemptive_s`).
4. The curves for fig_threshold: Eq. 1 against θ, the verification curve at offset 0
   with its per-threshold band over the same episode-bootstrap replicates as the
   verification intervals (`offset0_band`).

`evaluate_zoo` runs every model and gathers the stage's metrics, curves and table
(`preempt.analysis.zoo_table`).
"""

from __future__ import annotations

import logging
import time
from typing import Any

import numpy as np

from preempt import config
from preempt.analysis import days, intervals, policies
from preempt.analysis.bounds import ours_arrays
from preempt.analysis.select import (
    Grid,
    Traces,
    argmin_cell,
    cross_validate,
    crossing_grid,
    cv_folds,
    grid_makespan,
    threshold_grid,
)
from preempt.analysis.zoo_table import best_of, point, table_rows
from preempt.data.episodes import group_episodes
from preempt.detect.confusion import Confusion, durations
from preempt.detect.offline import start_indices, stream_traces
from preempt.detect.rule import NONE, POS, DecisionRule
from preempt.io import json_safe
from preempt.makespan.measured import eq1_prediction
from preempt.training.data import WindowDataModule

log = logging.getLogger(__name__)


def validation_ids(store: Any, params: dict[str, Any]) -> np.ndarray:
    """Attempt ids of the validation split the model was trained with (seeded)."""
    tcfg = params["train"]
    dm = WindowDataModule(
        store,
        window=int(params["data"]["window"]),
        experiment=tcfg["experiment"],
        val_fraction=float(tcfg["val_fraction"]),
        seed=int(params["seed"]),
        max_attempts=tcfg["max_attempts"],
    )
    return np.sort(np.asarray(dm.val_set.attempt_ids, dtype=np.int64))


def subsample(ids: np.ndarray, success: np.ndarray, limit: int | None, seed: int) -> np.ndarray:
    """At most `limit` of `ids`, seeded and outcome-balanced (CI-sized runs); sorted."""
    ids = np.asarray(ids, dtype=np.int64)
    if limit is None or limit >= ids.size:
        return ids
    rng = np.random.default_rng(seed)
    s = np.asarray(success, dtype=bool)
    half = limit // 2
    take = np.concatenate(
        [rng.permutation(ids[s])[:half], rng.permutation(ids[~s])[: limit - half]]
    )
    return np.sort(take)


def build_traces(
    store: Any,
    ids: np.ndarray,
    scorer: Any,
    rule: Any,
    time_source: str,
    dt: float,
    progress: bool = False,
) -> Traces:
    """Traces of `ids` under the rule's start (the offline detector's `stream_traces`)."""
    ids = np.asarray(ids, dtype=np.int64)
    starts = start_indices(store, ids, rule)
    probs, offsets = stream_traces(store, ids, scorer, starts, progress)
    lengths = np.diff(offsets)
    owner = np.repeat(np.arange(ids.size), lengths)
    local = np.arange(owner.size) - offsets[:-1][owner]
    index = starts[owner] + rule.window - 1 + local  # the window's last sample
    if time_source == "samples":
        step_time = (index + 1) * dt
    elif time_source == "timestamps":
        step_time = store.t[store.offsets[ids[owner]] + index].astype(np.float64)
    else:
        raise ValueError(f"time_source {time_source!r}: expected 'samples' or 'timestamps'")
    info = store.attempts.loc[ids]
    return Traces(
        probs=probs,
        step_time_s=np.asarray(step_time, dtype=np.float64),
        offsets=offsets.astype(np.int64),
        success=info["success"].to_numpy(dtype=bool),
        duration_s=durations(store, ids, time_source, dt),
        attempt_ids=ids,
    )


def cell_report(grid: Grid, traces: Traces, d: int, t: int) -> dict[str, Any]:
    """Confusion, mean times and Eq. 1 (all forms) of grid cell (δ index d, θ index t)."""
    conf = Confusion.from_decisions(
        traces.success, grid.code[d, t], grid.time_s[d, t], traces.duration_s
    )
    return {**conf.as_dict(), "eq1": eq1_prediction(conf.eq1_args(mtn_if_no_neg_s=0.0))}


def cv_curve(
    grid: Grid, success: np.ndarray, duration_s: np.ndarray, folds: int, seed: int
) -> np.ndarray:
    """Cross-validated predicted makespan per threshold (T,): for each θ the start offset
    is chosen on K-1 folds, the held-out fold decided with it, Eq. 1 on the pooled
    out-of-fold decisions (the honest curve for the figure)."""
    s = np.asarray(success, dtype=bool)
    fold = cv_folds(s, folds, seed)
    n_t, n = grid.thresholds.size, s.size
    code = np.zeros((n_t, n), dtype=np.int8)
    when = np.full((n_t, n), np.nan)
    cols = np.arange(n_t)
    for f in range(folds):
        held = fold == f
        surface = grid_makespan(grid.code, grid.time_s, s, duration_s, (~held).astype(float))
        best_d = np.argmin(surface, axis=0)  # (T,)
        code[:, held] = grid.code[best_d, cols][:, held]
        when[:, held] = grid.time_s[best_d, cols][:, held]
    return grid_makespan(code, when, s, duration_s)


def _curve(values: np.ndarray) -> list[float | None]:
    return [float(v) if np.isfinite(v) else None for v in values]


def _axes(
    selection: dict[str, Any], threshold: float, period: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(thresholds, start offsets, skipped offsets) of the rule grid: the paper's
    threshold always in it, offset 0 always, offsets off the model's decision period
    skipped."""
    thresholds = threshold_grid(selection["thresholds"])
    thresholds = np.unique(np.append(thresholds, float(threshold)))
    offsets = np.asarray(sorted({0, *(int(o) for o in selection["start_offsets"])}), dtype=np.int64)
    return thresholds, offsets[offsets % period == 0], offsets[offsets % period != 0]


def _curves(
    g_val: Grid,
    val: Traces,
    surface_ver: np.ndarray,
    surface_val: np.ndarray,
    folds: int,
    seed: int,
) -> dict[str, Any]:
    """Makespan against threshold for fig_threshold (key `curves`; `evaluate_traces`
    adds the verification band, `offset0_band`, once the bootstrap weights are drawn)."""
    best_d_per_t = np.argmin(surface_val, axis=0)
    cols = np.arange(g_val.thresholds.size)
    return {
        "thresholds": [float(x) for x in g_val.thresholds],
        "start_offsets": [int(x) for x in g_val.start_offsets],
        "training_cv_s": _curve(cv_curve(g_val, val.success, val.duration_s, folds, seed)),
        "training_validation_offset0_s": _curve(surface_val[0]),
        "verification_offset0_s": _curve(surface_ver[0]),
        "verification_best_offset_s": _curve(surface_ver[best_d_per_t, cols]),
        "best_offset_per_threshold": [int(g_val.start_offsets[d]) for d in best_d_per_t],
    }


def offset0_band(grid: Grid, traces: Traces, w: np.ndarray, confidence: float) -> dict[str, Any]:
    """Per-threshold percentile band of Eq. 1 (derived chain, unit step, the form of
    `grid_makespan`) at start offset 0 over the episode-bootstrap replicates `w` (B, n),
    the zoo's verification weights (`policies.Context.weights`), so the band and the
    points' `verification_intervals` come from the same draws. The convention of
    `intervals.interval`: a replicate where Eq. 1 is undefined (0 / 0) or infeasible
    (no success Pos or non-classified, `grid_makespan`'s INFEASIBLE) counts as an
    infinite makespan and is kept. Key `verification_offset0_band_s` of the curves:
    {lo, hi} per threshold (None where the bound is infinite), confidence, replicates.
    One (B, n) product per threshold: B x n floats at a time."""
    s = np.asarray(traces.success, dtype=bool)
    w = np.asarray(w, dtype=np.float64)
    lo = np.full(grid.thresholds.size, np.nan)
    hi = np.full(grid.thresholds.size, np.nan)
    for t in range(grid.thresholds.size):
        code, when = grid.code[0, t], grid.time_s[0, t]
        with np.errstate(divide="ignore", invalid="ignore"):
            value = ours_arrays(w, s, code, when, traces.duration_s)[intervals.EQ1_KEY]
        feasible = w @ (((code == POS) | (code == NONE)) & s).astype(np.float64) > 0
        value = np.where(feasible & ~np.isnan(value), value, np.inf)
        lo[t], hi[t] = intervals.interval(value, confidence)
    return {
        "lo": _curve(lo),
        "hi": _curve(hi),
        "confidence": float(confidence),
        "replicates": int(w.shape[0]),
    }


def _check_grid(name: str, grid_value: float, detect_value: float | None) -> None:
    """The grid's Eq. 1 at the paper's rule is the detect stage's form (one evaluator)."""
    ref = detect_value
    if ref is not None and np.isfinite(grid_value) and abs(grid_value - ref) > 1e-9 * max(1.0, ref):
        raise AssertionError(f"{name}: grid Eq. 1 {grid_value} != detect's form {ref}")


def _policy_context(
    store: Any,
    params: dict[str, Any],
    val: Traces,
    ver: Traces,
    fold: np.ndarray,
    commit_threshold: float,
) -> policies.Context:
    """The training durations, folds and verification bootstrap every policy shares."""
    time_source = str(config.section(params, "stats", "time_source"))
    dt = float(config.section(params, "data", "sample_period_s"))
    train_ids = store.ids(str(params["train"]["experiment"]))
    boot = config.section(params, "zoo", "policies", "bootstrap")
    experiment = str(config.section(params, "detect", "experiment"))
    episode = group_episodes(store.select(experiment), time_source, dt).attempt_episode
    ver_episode = episode.loc[ver.attempt_ids].to_numpy()
    replicates, seed = (
        int(boot["replicates"]),
        int(config.section(params, "zoo", "selection", "seed")),
    )
    return policies.Context(
        val=val,
        ver=ver,
        fold=fold,
        train_ids=np.asarray(train_ids, dtype=np.int64),
        train_success=store.attempts.loc[train_ids, "success"].to_numpy(dtype=bool),
        train_duration_s=durations(store, train_ids, time_source, dt),
        commit_threshold=commit_threshold,
        dt_s=dt,
        weights=intervals.weights(ver_episode, replicates, seed),
        confidence=float(boot["confidence"]),
        # each training attempt its own cluster; the same draws for every entry with the
        # same training attempts, so their out-of-fold scores can be paired
        train_weights=intervals.weights(
            np.arange(val.n), replicates, int(config.section(params, "seed"))
        ),
        by_day=tuple(
            days.split(attempt_days(store, params, ver.attempt_ids), ver_episode, replicates, seed)
        ),
    )


def attempt_days(store: Any, params: dict[str, Any], ids: np.ndarray) -> np.ndarray:
    """The recording day (lab-local ISO date, `preempt.analysis.days`) of each attempt."""
    offset = float(config.section(params, "zoo", "days", "lab_utc_offset_h"))
    return days.recording_days(store.attempts.loc[ids, "start_time"], offset)


def day_record(store: Any, params: dict[str, Any], ver_ids: np.ndarray) -> dict[str, Any]:
    """The recording days of the training and verification attempts with their attempt
    counts, and each verification day's distance from the last training day."""
    train_ids = np.asarray(store.ids(str(params["train"]["experiment"])), dtype=np.int64)
    train = _counts(attempt_days(store, params, train_ids))
    ver = _counts(attempt_days(store, params, np.asarray(ver_ids, dtype=np.int64)))
    last = max(train) if train else None
    return {
        "definition": "calendar date of the attempt's start time in the lab's local time",
        "lab_utc_offset_h": float(config.section(params, "zoo", "days", "lab_utc_offset_h")),
        "training": train,
        "verification": ver,
        "days_since_training": {d: days.days_between(last, d) for d in ver} if last else {},
    }


def _counts(dates: np.ndarray) -> dict[str, int]:
    values, counts = np.unique(np.asarray(dates, dtype=str), return_counts=True)
    return {str(v): int(c) for v, c in zip(values, counts, strict=True)}


def evaluate_model(
    name: str,
    scorer: Any,
    store: Any,
    params: dict[str, Any],
    verification_ids: np.ndarray,
    progress: bool = False,
) -> dict[str, Any]:
    """Everything the zoo reports about one model, its rules chosen on the validation
    split it was trained with (JSON-ready dict, curves included)."""
    zoo, rule = config.section(params, "zoo"), _rule(params)
    time_source, dt = _timing(params)
    t0 = time.perf_counter()
    val_ids = validation_ids(store, params)
    val_success = store.attempts.loc[val_ids, "success"].to_numpy(dtype=bool)
    val_ids = subsample(val_ids, val_success, zoo["max_attempts"], int(zoo["selection"]["seed"]))
    val = build_traces(store, val_ids, scorer, rule, time_source, dt, progress)
    ver = build_traces(store, verification_ids, scorer, rule, time_source, dt, progress)
    fold = cv_folds(
        val.success, min(int(zoo["selection"]["folds"]), val.n), int(zoo["selection"]["seed"])
    )
    header = {"model": name, "deployed": "single", "chosen_on": "validation"}
    period = int(getattr(scorer, "decision_period", 1))
    return evaluate_traces(header, val, ver, fold, period, store, params, time.perf_counter() - t0)


def evaluate_crossfit(
    name: str,
    deployed: str,
    out_of_fold: Any,
    scorer: Any,
    store: Any,
    params: dict[str, Any],
    verification_ids: np.ndarray,
    progress: bool = False,
) -> dict[str, Any]:
    """The zoo's entry for a cross-fitted model (`preempt.training.crossfit`): rules,
    policies and calibration chosen on the out-of-fold traces of every training attempt
    (`out_of_fold`, an `analysis.oof.OutOfFold`, with its folds), judged once on the
    verification attempts by `scorer`, the deployed detector (`deployed`: the fold
    `ensemble` or the `refit` on all attempts). Entry name NAME@DEPLOYED."""
    rule = _rule(params)
    time_source, dt = _timing(params)
    t0 = time.perf_counter()
    ver = build_traces(store, verification_ids, scorer, rule, time_source, dt, progress)
    header = {
        "model": f"{name}@{deployed}",
        "base_model": name,
        "deployed": deployed,
        "chosen_on": "out_of_fold",
    }
    period = int(getattr(scorer, "decision_period", 1))
    val, fold = out_of_fold.traces, np.asarray(out_of_fold.fold, dtype=np.int64)
    return evaluate_traces(header, val, ver, fold, period, store, params, time.perf_counter() - t0)


def _rule(params: dict[str, Any]) -> DecisionRule:
    return DecisionRule.from_params(
        config.section(params, "detect"), window=int(params["data"]["window"])
    )


def _timing(params: dict[str, Any]) -> tuple[str, float]:
    """(stats.time_source, data.sample_period_s)."""
    time_source = str(config.section(params, "stats", "time_source"))
    return time_source, float(config.section(params, "data", "sample_period_s"))


def evaluate_traces(
    header: dict[str, Any],
    val: Traces,
    ver: Traces,
    fold: np.ndarray,
    period: int,
    store: Any,
    params: dict[str, Any],
    traces_s: float,
) -> dict[str, Any]:
    """One zoo entry from its training traces `val` (with each attempt's policy fold) and
    verification traces `ver`: the paper's rule, the CV rule, every policy, the curves."""
    sel, rule = config.section(params, "zoo", "selection"), _rule(params)
    name = str(header["model"])
    thresholds, offsets, skipped = _axes(sel, rule.threshold, period)
    seed, folds = int(sel["seed"]), min(int(sel["folds"]), val.n)

    t1 = time.perf_counter()
    g_val = crossing_grid(val, thresholds, offsets, rule.inclusive)
    chosen = cross_validate(g_val, val.success, val.duration_s, folds, seed)
    g_ver = crossing_grid(ver, thresholds, offsets, rule.inclusive)
    t_select = time.perf_counter() - t1

    d_paper, t_paper = 0, int(np.flatnonzero(thresholds == rule.threshold)[0])
    d_cv = int(np.flatnonzero(offsets == chosen.start_offset_samples)[0])
    t_cv = int(np.flatnonzero(thresholds == chosen.threshold)[0])
    surface_ver = grid_makespan(g_ver.code, g_ver.time_s, ver.success, ver.duration_s)
    paper_ver = cell_report(g_ver, ver, d_paper, t_paper)
    out = {
        **header,
        "decision_period": period,
        "start_offsets_skipped": [int(o) for o in skipped],
        "validation_attempts": [int(i) for i in val.attempt_ids],
        "verification_attempts": int(ver.n),
        "windows": {"validation": int(val.probs.shape[0]), "verification": int(ver.probs.shape[0])},
        "wall_s": {"traces": traces_s, "selection": t_select},
        "paper_rule": {
            "threshold": float(rule.threshold),
            "start_offset_samples": 0,
            "training_validation": cell_report(g_val, val, d_paper, t_paper),
            "verification": paper_ver,
        },
        "cv_rule": {
            **chosen.as_dict(),
            "training_validation": cell_report(g_val, val, d_cv, t_cv),
            "verification": cell_report(g_ver, ver, d_cv, t_cv),
        },
        "curves": _curves(g_val, val, surface_ver, chosen.surface_s, folds, seed),
    }
    t2 = time.perf_counter()
    ctx = _policy_context(store, params, val, ver, fold, float(rule.threshold))
    out["curves"]["verification_offset0_band_s"] = offset0_band(
        g_ver, ver, ctx.weights, ctx.confidence
    )
    fixed = {
        "paper_rule": (g_ver.code[d_paper, t_paper], g_ver.time_s[d_paper, t_paper]),
        "cv_rule": (g_ver.code[d_cv, t_cv], g_ver.time_s[d_cv, t_cv]),
    }
    training = {
        "paper_rule": (g_val.code[d_paper, t_paper], g_val.time_s[d_paper, t_paper]),
        "cv_rule": cv_rule_decisions(g_val, val, folds, seed, chosen.cv_makespan_s),
    }
    _add_policies(out, ctx, config.section(params, "zoo", "policies"), fixed, training)
    out["wall_s"]["policies"] = time.perf_counter() - t2
    _check_grid(name, surface_ver[d_paper, t_paper], paper_ver["eq1"]["derived_step1_s"])
    assert argmin_cell(chosen.surface_s) == (d_cv, t_cv)
    _log_rules(name, out, chosen)
    return out


def cv_rule_decisions(
    grid: Grid, traces: Traces, folds: int, seed: int, cv_makespan_s: float | None
) -> tuple[np.ndarray, np.ndarray]:
    """The CV rule's pooled out-of-fold decisions on `traces` (`select.cross_validate`
    scores them but does not return them): each fold decided by the cell chosen on the
    others. Checked against the CV estimate they must reproduce."""
    s = np.asarray(traces.success, dtype=bool)
    fold = cv_folds(s, folds, seed)
    code, when = np.zeros(s.size, dtype=np.int8), np.full(s.size, np.nan)
    for f in range(folds):
        held = fold == f
        weight = (~held).astype(float)
        d, t = argmin_cell(grid_makespan(grid.code, grid.time_s, s, traces.duration_s, weight))
        code[held], when[held] = grid.code[d, t, held], grid.time_s[d, t, held]
    value = grid_makespan(code[None], when[None], s, traces.duration_s)[0]
    if cv_makespan_s is not None and not np.isclose(value, cv_makespan_s):
        raise AssertionError(f"CV decisions give {value} s, the CV estimate {cv_makespan_s} s")
    return code, when


def _add_policies(
    out: dict[str, Any],
    ctx: Any,
    settings: Any,
    fixed: dict[str, tuple[Any, Any]],
    training: dict[str, tuple[Any, Any]],
) -> None:
    """Every policy of `settings` into `out`; the fixed rules' verification intervals;
    the bootstrap draws (verification, training, verification per day) for the stage's
    paired choices and comparisons."""
    evaluated = policies.evaluate(ctx, settings, fixed, training)
    out["policies"], fixed_intervals, out["_draws"], out["_train_draws"] = evaluated[:4]
    out["_day_draws"] = evaluated[4]
    for key, value in fixed_intervals.items():
        out[key]["verification_intervals"] = value


def _log_rules(name: str, out: dict[str, Any], chosen: Any) -> None:
    """One log line: the paper rule and the CV rule, on validation and verification."""
    paper, cv = out["paper_rule"], out["cv_rule"]
    log.info(
        "%s: paper rule val %.1f s / verification %s s; CV rule θ=%.4g δ=%d: CV %s s, "
        "verification %s s (traces %.0f s, selection %.2f s)",
        name,
        paper["training_validation"]["eq1"]["derived_step1_s"] or float("nan"),
        paper["verification"]["eq1"]["derived_step1_s"],
        chosen.threshold,
        chosen.start_offset_samples,
        chosen.cv_makespan_s,
        cv["verification"]["eq1"]["derived_step1_s"],
        out["wall_s"]["traces"],
        out["wall_s"]["selection"],
    )


def verification_ids(store: Any, params: dict[str, Any]) -> np.ndarray:
    """The reactive verification attempts every model is reported on (subsampled for CI
    runs by params zoo.max_attempts, outcome-balanced and seeded)."""
    zoo = config.section(params, "zoo")
    ids = store.ids(str(config.section(params, "detect", "experiment")))
    success = store.attempts.loc[ids, "success"].to_numpy(dtype=bool)
    return subsample(ids, success, zoo["max_attempts"], int(zoo["selection"]["seed"]))


def _row_entries(
    rows: list[dict[str, Any]], entries: list[dict[str, Any]]
) -> list[tuple[dict[str, Any], dict[str, Any]]]:
    """Each table row with its model's entry."""
    by_model = {e["model"]: e for e in entries}
    return [(r, by_model[r["model"]]) for r in rows]


def _choice(
    rows: list[dict[str, Any]], entries: list[dict[str, Any]]
) -> list[tuple[dict[str, Any], dict[str, Any]]]:
    """The (row, entry) pairs the best detector is chosen among: those scored on the
    out-of-fold traces of every training attempt where the zoo has any (a score on the
    out-of-fold attempts and one on a validation split are on different attempts, not
    comparable), else every row."""
    pairs = _row_entries(rows, entries)
    return [(r, e) for r, e in pairs if e.get("chosen_on") == "out_of_fold"] or pairs


def _rule_key(rule: str) -> str:
    """A table row's rule name as its entry's key."""
    return {"paper": "paper_rule", "cv": "cv_rule"}.get(rule, rule)


def _guarded(
    candidate: dict[str, Any] | None,
    choice: list[tuple[dict[str, Any], dict[str, Any]]],
    train_draws: dict[str, dict[str, Any]],
    zoo: dict[str, Any],
) -> tuple[dict[str, Any] | None, dict[str, Any] | None]:
    """(best row, how it was chosen): the row of lowest training score, kept only if its
    paired training difference (the same training attempts, bootstrapped) against the
    reference row, `zoo.reference`'s paper rule among the choice's entries (its
    @ensemble where cross-fitted), has an interval below 0; otherwise the reference row.
    The lowest of some 45 noisy scores is not a ranking without an interval."""
    pairs = {(r["model"], r["rule"]): (r, e) for r, e in choice}
    names = (f"{zoo['reference']}@ensemble", str(zoo["reference"]))
    ref = next(((m, "paper") for m in names if (m, "paper") in pairs), None)
    if candidate is None or ref is None:
        return candidate, None
    (ref_row, ref_entry), cand = pairs[ref], (candidate["model"], candidate["rule"])
    info: dict[str, Any] = {
        "candidate": {"model": cand[0], "rule": cand[1], "score_s": candidate["training_score_s"]},
        "reference": {"model": ref[0], "rule": "paper"},
        "training_vs_reference": None,
    }
    if cand == ref or pairs[cand][1]["validation_attempts"] != ref_entry["validation_attempts"]:
        return candidate, {**info, "kept": True}  # nothing to pair it with
    conf = float(zoo["policies"]["bootstrap"]["confidence"])
    diff = intervals.paired(
        train_draws[cand[0]][_rule_key(cand[1])], train_draws[ref[0]]["paper_rule"], conf
    )
    high = diff["eq1"]["ci_s"][1]
    kept = high is not None and high < 0
    return (candidate if kept else ref_row), {**info, "training_vs_reference": diff, "kept": kept}


def _versus_single(
    entries: list[dict[str, Any]], draws: dict[str, dict[str, Any]], zoo: dict[str, Any]
) -> dict[str, Any]:
    """Each cross-fitted entry's paper rule against its single model's paper rule, paired
    on the same verification replicates: what the deployed detector itself changes."""
    conf = float(zoo["policies"]["bootstrap"]["confidence"])
    return {
        e["model"]: {
            "single": e["base_model"],
            "rule": "paper_rule",
            **intervals.paired(
                draws[e["model"]]["paper_rule"], draws[e["base_model"]]["paper_rule"], conf
            ),
        }
        for e in entries
        if e.get("base_model") in draws
    }


def _oof_attempts(entries: list[dict[str, Any]]) -> int | None:
    """The out-of-fold attempts the cross-fitted entries were scored on (None: none)."""
    sizes = {len(e["validation_attempts"]) for e in entries if e.get("chosen_on") == "out_of_fold"}
    return max(sizes) if sizes else None


def _versus_paper(
    best: dict[str, Any] | None, draws: dict[str, dict[str, Any]], zoo: dict[str, Any]
) -> dict[str, Any] | None:
    """The best row against the paper's rule on the reference model `zoo.reference`
    (paired over the same verification replicates); None without a best or that model."""
    reference = str(zoo["reference"])
    if best is None or reference not in draws:
        return None
    key = _rule_key(best["rule"])
    conf = float(zoo["policies"]["bootstrap"]["confidence"])
    diff = intervals.paired(draws[best["model"]][key], draws[reference]["paper_rule"], conf)
    return {"reference": {"model": reference, "rule": "paper"}, **diff}


def _versus_paper_per_day(
    best: dict[str, Any] | None, day_draws: dict[str, days.DayDraws], zoo: dict[str, Any]
) -> dict[str, Any] | None:
    """`_versus_paper` on each recording day: the best row against the reference model's
    paper rule, paired over that day's replicates (shared by every model's traces)."""
    reference = str(zoo["reference"])
    if best is None or reference not in day_draws:
        return None
    conf = float(zoo["policies"]["bootstrap"]["confidence"])
    mine, ref = (
        day_draws[best["model"]][_rule_key(best["rule"])],
        day_draws[reference]["paper_rule"],
    )
    return {
        "reference": {"model": reference, "rule": "paper"},
        "days": {d: intervals.paired(mine[d], ref[d], conf) for d in mine},
    }


def _training_vs_verification(
    best: dict[str, Any] | None,
    draws: dict[str, dict[str, Any]],
    train_draws: dict[str, dict[str, Any]],
    zoo: dict[str, Any],
) -> dict[str, Any] | None:
    """The best row's verification Eq. 1 minus its out-of-fold training score (positive:
    verification is slower than training promised), with the interval of the difference
    of two independent bootstraps (training attempts, verification episodes: disjoint
    samples, so replicate b of each is drawn independently). The choice's own optimism
    (the lowest of many noisy scores) is not in that interval."""
    if best is None:
        return None
    key = _rule_key(best["rule"])
    train = train_draws.get(best["model"], {}).get(key)
    if train is None:
        return None
    ver, conf = draws[best["model"]][key], float(zoo["policies"]["bootstrap"]["confidence"])
    return {
        "model": best["model"],
        "rule": best["rule"],
        "sign": "verification minus training (positive: verification slower)",
        "training": intervals.summary(train, conf),
        "verification": intervals.summary(ver, conf),
        "difference": intervals.paired(ver, train, conf),
    }


def summarize(
    entries: list[dict[str, Any]],
    params: dict[str, Any],
    n_verification: int,
    measured_preemptive_s: float | None,
    recording: dict[str, Any],
) -> tuple[dict[str, Any], dict[str, Any], list[dict[str, Any]]]:
    """(metrics, curves, table rows) of the stage from every model's `evaluate_model`;
    `recording`: the attempts' recording days (`day_record`)."""
    zoo = config.section(params, "zoo")
    draws = {e["model"]: e.pop("_draws") for e in entries}
    train_draws = {e["model"]: e.pop("_train_draws") for e in entries}
    day_draws = {e["model"]: e.pop("_day_draws") for e in entries}
    rows = table_rows(entries)
    choice = _choice(rows, entries)
    best, guard = _guarded(best_of([r for r, _ in choice]), choice, train_draws, zoo)
    stopping_rows = [
        r for r, e in choice if e.get("policies", {}).get(r["rule"], {}).get("kind") == "stopping"
    ]
    single = [e for e in entries if e.get("chosen_on") != "out_of_fold"]
    summary = {
        "reference": zoo["reference"],
        "selection": {
            "chosen_on": choice[0][1].get("chosen_on", "validation") if choice else None,
            "validation_attempts": len(single[0]["validation_attempts"]) if single else 0,
            "out_of_fold_attempts": _oof_attempts(entries),
            "verification_attempts": n_verification,
            "folds": int(zoo["selection"]["folds"]),
            "seed": int(zoo["selection"]["seed"]),
            "objective": "Eq. 1 derived chain, unit step, apply_validity=False",
        },
        "measured_preemptive_s": measured_preemptive_s,
        "best": best,
        "choice": guard,
        "best_vs_paper_rule": _versus_paper(best, draws, zoo),
        "best_vs_paper_rule_per_day": _versus_paper_per_day(best, day_draws, zoo),
        "deployed_vs_single": _versus_single(entries, draws, zoo),
        "stopping_best": best_of(stopping_rows),
        "recording_days": recording,
        "best_training_vs_verification": _training_vs_verification(best, draws, train_draws, zoo),
    }
    metrics = {
        **summary,
        "models": {e["model"]: {k: v for k, v in e.items() if k != "curves"} for e in entries},
    }
    curves = {
        "measured_preemptive_s": measured_preemptive_s,
        "best": best,
        "reference": summary["reference"],
        "models": {
            e["model"]: {
                "curves": e["curves"],
                "decision_period": e["decision_period"],
                "paper_rule": point(e["paper_rule"]),
                "cv_rule": point(e["cv_rule"]),
            }
            for e in entries
        },
    }
    return json_safe(metrics), json_safe(curves), rows
