"""One zoo model through the protocol: traces, rule selection, reactive verification.

1. Traces (every stride-1 window from the rule's start; a model with a decision period
   scores every k-th window and holds it, `preempt.detect.scorer.PeriodicScorer`) on the
   held-out validation split of the training experiment (the same seeded split the
   training used: `preempt.training.data.WindowDataModule` rebuilt from the model's
   parameters, so it cannot drift) and on the reactive verification set.
2. The rule: threshold and start offset chosen by K-fold cross-validation of Eq. 1's
   predicted makespan on the validation attempts (`preempt.detect.select`), the final
   rule on all of them; the paper's rule (0.90, offset 0) beside it.
3. Each rule once on the verification set: confusion, MTS/MTF/MTN/MTP and Eq. 1 (the
   detect stage's `eq1_prediction`, so the forms agree with results row
   `eq1_predicted_preemptive_s`).
"""

from __future__ import annotations

import logging
import time
from typing import Any

import numpy as np

from preempt.detect.select import Grid, Traces

log = logging.getLogger(__name__)


def validation_ids(store: Any, params: dict[str, Any]) -> np.ndarray:
    """Attempt ids of the validation split the model was trained with (seeded)."""
    from preempt.training.data import WindowDataModule

    tcfg = params["train"]
    dm = WindowDataModule(
        store,
        window=int(params["data"]["window"]),
        experiment=tcfg["experiment"],
        val_fraction=float(tcfg["val_fraction"]),
        seed=int(params["seed"]),
        max_attempts=tcfg.get("max_attempts"),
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
    from preempt.detect.confusion import durations
    from preempt.detect.offline import start_indices, stream_traces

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
    from preempt.detect.confusion import Confusion
    from preempt.detect.stage import eq1_prediction

    conf = Confusion.from_decisions(
        traces.success, grid.code[d, t], grid.time_s[d, t], traces.duration_s
    )
    return {**conf.as_dict(), "eq1": eq1_prediction(conf)}


def cv_curve(
    grid: Grid, success: np.ndarray, duration_s: np.ndarray, folds: int, seed: int
) -> np.ndarray:
    """Cross-validated predicted makespan per threshold (T,): for each θ the start offset
    is chosen on K-1 folds, the held-out fold decided with it, Eq. 1 on the pooled
    out-of-fold decisions (the honest curve for the figure)."""
    from preempt.detect.select import cv_folds, grid_makespan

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


def evaluate_model(
    name: str,
    scorer: Any,
    store: Any,
    params: dict[str, Any],
    verification_ids: np.ndarray,
    progress: bool = False,
) -> dict[str, Any]:
    """Everything the zoo reports about one model (JSON-ready dict, curves included)."""
    from preempt import config
    from preempt.detect.rule import DecisionRule
    from preempt.detect.select import (
        argmin_cell,
        cross_validate,
        crossing_grid,
        grid_makespan,
        threshold_grid,
    )

    zoo = config.section(params, "zoo")
    sel = zoo["selection"]
    det = config.section(params, "detect")
    rule = DecisionRule.from_params(det, window=int(params["data"]["window"]))
    time_source = str(config.section(params, "stats", "time_source"))
    dt = float(config.section(params, "data", "sample_period_s"))
    period = int(getattr(scorer, "decision_period", 1))
    thresholds = threshold_grid(sel["thresholds"])
    thresholds = np.unique(np.append(thresholds, float(rule.threshold)))
    offsets = np.asarray(sorted({0, *(int(o) for o in sel["start_offsets"])}), dtype=np.int64)
    skipped = offsets[offsets % period != 0]
    offsets = offsets[offsets % period == 0]
    seed = int(sel.get("seed", params["seed"]))
    folds = int(sel["folds"])

    t0 = time.perf_counter()
    val_ids = validation_ids(store, params)
    val_success = store.attempts.loc[val_ids, "success"].to_numpy(dtype=bool)
    val_ids = subsample(val_ids, val_success, zoo.get("max_attempts"), seed)
    val = build_traces(store, val_ids, scorer, rule, time_source, dt, progress)
    ver = build_traces(store, verification_ids, scorer, rule, time_source, dt, progress)
    t_traces = time.perf_counter() - t0

    t1 = time.perf_counter()
    g_val = crossing_grid(val, thresholds, offsets, rule.inclusive)
    chosen = cross_validate(g_val, val.success, val.duration_s, min(folds, val.n), seed)
    g_ver = crossing_grid(ver, thresholds, offsets, rule.inclusive)
    t_select = time.perf_counter() - t1

    d_paper, t_paper = 0, int(np.flatnonzero(thresholds == rule.threshold)[0])
    d_cv = int(np.flatnonzero(offsets == chosen.start_offset_samples)[0])
    t_cv = int(np.flatnonzero(thresholds == chosen.threshold)[0])
    surface_val = chosen.surface_s
    surface_ver = grid_makespan(g_ver.code, g_ver.time_s, ver.success, ver.duration_s)
    best_d_per_t = np.argmin(surface_val, axis=0)
    cols = np.arange(thresholds.size)
    paper_val = cell_report(g_val, val, d_paper, t_paper)
    out = {
        "model": name,
        "decision_period": period,
        "start_offsets_skipped": [int(o) for o in skipped],
        "validation_attempts": [int(i) for i in val_ids],
        "verification_attempts": int(ver.n),
        "windows": {"validation": int(val.probs.shape[0]), "verification": int(ver.probs.shape[0])},
        "wall_s": {"traces": t_traces, "selection": t_select},
        "paper_rule": {
            "threshold": float(rule.threshold),
            "start_offset_samples": 0,
            "training_validation": paper_val,
            "verification": cell_report(g_ver, ver, d_paper, t_paper),
        },
        "cv_rule": {
            **chosen.as_dict(),
            "training_validation": cell_report(g_val, val, d_cv, t_cv),
            "verification": cell_report(g_ver, ver, d_cv, t_cv),
        },
        "curves": {
            "thresholds": [float(x) for x in thresholds],
            "start_offsets": [int(x) for x in offsets],
            "training_cv_s": _curve(
                cv_curve(g_val, val.success, val.duration_s, min(folds, val.n), seed)
            ),
            "training_validation_offset0_s": _curve(surface_val[0]),
            "verification_offset0_s": _curve(surface_ver[0]),
            "verification_best_offset_s": _curve(surface_ver[best_d_per_t, cols]),
            "best_offset_per_threshold": [int(offsets[d]) for d in best_d_per_t],
        },
    }
    check = surface_ver[d_paper, t_paper]
    ref = out["paper_rule"]["verification"]["eq1"]["derived_step1_s"]
    if ref is not None and np.isfinite(check) and abs(check - ref) > 1e-9 * max(1.0, ref):
        raise AssertionError(f"{name}: grid Eq. 1 {check} != detect's form {ref}")
    d_best, t_best = argmin_cell(surface_val)
    assert (d_best, t_best) == (d_cv, t_cv)
    log.info(
        "%s: paper rule val %.1f s / verification %s s; CV rule θ=%.4g δ=%d: CV %s s, "
        "verification %s s (traces %.0f s, selection %.2f s)",
        name,
        paper_val["eq1"]["derived_step1_s"] or float("nan"),
        out["paper_rule"]["verification"]["eq1"]["derived_step1_s"],
        chosen.threshold,
        chosen.start_offset_samples,
        chosen.cv_makespan_s,
        out["cv_rule"]["verification"]["eq1"]["derived_step1_s"],
        t_traces,
        t_select,
    )
    return out
