"""Every decision policy of the zoo on one model's traces: fitted on training, judged once.

Policies beside the paper's fixed rule and the CV-selected (θ, δ) of
`preempt.analysis.select` (params `zoo.policies`):
- `stopping` variants (`preempt.analysis.stopping`): the makespan-optimal rule
  (`horizon: any`) and issue 17's inequality (`horizon: end`), each with or without the
  paper's commit on Pos (`commit: true`: P(success) above the rule's threshold ends the
  watching). V is the fixed point on the training traces, the durations are the training
  experiment's attempts;
- the same `stopping` variants on calibrated P(failure) (`calibrated: true`): a
  calibrator (`preempt.analysis.calibration`, params `zoo.policies.calibration`) fitted
  on the training traces' windows, then the rule on the calibrated traces. Their commit
  stays the paper's Pos (raw P(success) above the threshold, mapped onto the calibrated
  scale: `commit_on_calibrated`), so a calibrated variant differs from its raw one only
  where the abort band reads the probabilities; each gets its paired difference against
  that raw variant (`vs_uncalibrated`);
- `timed_threshold` (`preempt.analysis.timed_threshold`): θ(t) per time bin, commit or
  not, searched on the training traces.

Training score (what ranks the zoo's rows): Eq. 1 (derived, unit step) of the pooled
out-of-fold decisions on the training traces, with the folds of the CV rule; a fold's
policy is fitted without the fold (for the stopping rule also its durations, for a
calibrated one also its calibrator). The final policy (and calibrator) is fitted on all
training traces and decides the verification attempts once. Verification: confusion,
Eq. 1 and the episode-bootstrap intervals of Eq. 1 and the replay, and the paired
difference against the paper's rule (`preempt.analysis.intervals`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from preempt.analysis import calibration, intervals, stopping, timed_threshold
from preempt.analysis.select import Traces, threshold_grid
from preempt.detect.confusion import Confusion
from preempt.makespan.measured import eq1_prediction

Decisions = tuple[np.ndarray, np.ndarray]


@dataclass(frozen=True)
class Context:
    """What every policy of one model is fitted on and judged with."""

    val: Traces  # training traces (the choice's attempts)
    ver: Traces  # verification traces (judged once)
    fold: np.ndarray  # fold id per training trace attempt
    train_ids: np.ndarray  # the training experiment's attempts (durations)
    train_success: np.ndarray
    train_duration_s: np.ndarray
    commit_threshold: float  # the paper's rule threshold: its Pos commits
    dt_s: float
    weights: np.ndarray  # (B, n_ver) episode bootstrap of the verification attempts
    confidence: float


def report(traces: Traces, code: np.ndarray, time_s: np.ndarray) -> dict[str, Any]:
    """Confusion, mean times and Eq. 1 (all forms) of decisions on `traces`."""
    conf = Confusion.from_decisions(traces.success, code, time_s, traces.duration_s)
    return {**conf.as_dict(), "eq1": eq1_prediction(conf.eq1_args(mtn_if_no_neg_s=0.0))}


def _durations(ctx: Context, weight: np.ndarray | None) -> stopping.Durations:
    """The training durations without the training traces' attempts of weight 0."""
    keep = np.ones(ctx.train_ids.size, dtype=bool)
    if weight is not None:
        keep = ~np.isin(ctx.train_ids, ctx.val.attempt_ids[weight == 0])
    return stopping.Durations.from_outcomes(ctx.train_success[keep], ctx.train_duration_s[keep])


def _fitted(
    ctx: Context,
    fit: Callable[[np.ndarray | None], Any],
    apply: Callable[[Any, Traces], Decisions],
) -> tuple[Any, dict[str, Any], Decisions]:
    """(final policy, training numbers, verification decisions) of one policy family."""
    oof = stopping.out_of_fold(ctx.val, ctx.fold, lambda w: apply(fit(w), ctx.val))
    final = fit(None)
    training = {
        "cv_makespan_s": stopping.makespan(*oof, ctx.val, None, "eq1"),
        "cv_renewal_s": stopping.makespan(*oof, ctx.val, None, "renewal"),
        "training_validation": report(ctx.val, *apply(final, ctx.val)),
    }
    return final, training, apply(final, ctx.ver)


def commit_on_calibrated(cal: calibration.Calibrator, threshold: float) -> float:
    """The paper's Pos on the calibrated scale: raw P(success) > θ is calibrated
    P(success) > 1 - cal(1 - θ) for an increasing calibrator (temperature and Platt with
    a positive slope; isotonic up to its flat steps, where it commits a little less)."""
    return float(1.0 - cal.apply(np.array([1.0 - threshold]))[0])


def _settings(
    ctx: Context, spec: dict[str, Any], cfg: dict[str, Any], cal: calibration.Calibrator | None
) -> stopping.Settings:
    commit = None
    if spec["commit"]:
        raw = ctx.commit_threshold
        commit = raw if cal is None else commit_on_calibrated(cal, raw)
    fp = cfg["fixed_point"]
    return stopping.Settings(
        horizon=str(spec["horizon"]),
        commit_threshold=commit,
        restart_cost_s=float(cfg["restart_cost_s"]),
        dt_s=ctx.dt_s,
        t_max_s=float(ctx.train_duration_s.max()) + ctx.dt_s,
        iterations=int(fp["iterations"]),
        tolerance_s=float(fp["tolerance_s"]),
    )


@dataclass(frozen=True)
class StoppingFit:
    """A fitted stopping variant: its calibrator (None: raw probabilities) and rule."""

    calibrator: calibration.Calibrator | None
    solution: stopping.Solution

    def decide(self, traces: Traces) -> Decisions:
        return stopping.apply(self.solution.policy, _read(traces, self.calibrator))


def _read(traces: Traces, cal: calibration.Calibrator | None) -> Traces:
    """`traces` as a stopping variant reads them: calibrated where it has a calibrator."""
    return traces if cal is None else calibration.calibrated_traces(traces, cal)


def is_calibrated(spec: dict[str, Any]) -> bool:
    """Whether a `zoo.policies.stopping` variant reads calibrated probabilities."""
    return bool(spec.get("calibrated", False))


def stopping_fit(
    ctx: Context, spec: dict[str, Any], cfg: dict[str, Any]
) -> Callable[[np.ndarray | None], StoppingFit]:
    """The fit of one stopping variant on the training attempts of weight > 0 (None:
    all): a calibrated variant's calibrator sees only those attempts' windows, as its
    rule sees only their decisions and durations."""

    def fit(weight: np.ndarray | None) -> StoppingFit:
        cal = None
        if is_calibrated(spec):
            keep = None if weight is None else np.asarray(weight) > 0
            method, weighting = (str(cfg["calibration"][k]) for k in ("method", "weighting"))
            cal = calibration.fit_traces(ctx.val, method, weighting, keep)
        settings = _settings(ctx, spec, cfg, cal)
        solution = stopping.solve(_read(ctx.val, cal), _durations(ctx, weight), settings, weight)
        return StoppingFit(cal, solution)

    return fit


def _calibration_scores(ctx: Context, cfg: dict[str, Any]) -> dict[str, float]:
    """Window Brier and ECE of the training traces, raw and calibrated out of fold (each
    fold by the calibrator its stopping fit uses)."""
    method, weighting = (str(cfg["calibration"][k]) for k in ("method", "weighting"))
    p_cal = calibration.cross_calibrate(ctx.val, ctx.fold, method, weighting)
    y, w = calibration.window_labels(ctx.val, weighting)
    p_raw = ctx.val.probs[:, 1]
    keep = ~np.isnan(p_raw)
    return {
        "brier_window_raw": calibration.brier(p_raw[keep], y[keep], w[keep]),
        "brier_window_oof": calibration.brier(p_cal[keep], y[keep], w[keep]),
        "ece_window_raw": calibration.ece(p_raw[keep], y[keep], w[keep]),
        "ece_window_oof": calibration.ece(p_cal[keep], y[keep], w[keep]),
    }


def _stopping(ctx: Context, spec: dict[str, Any], cfg: dict[str, Any]) -> tuple[Any, ...]:
    final, training, ver = _fitted(ctx, stopping_fit(ctx, spec, cfg), StoppingFit.decide)
    sol, cal = final.solution, final.calibrator
    info = {
        **sol.policy.as_dict(),
        "fixed_point_converged": sol.converged,
        "fixed_point_path_s": sol.path_s,
        "in_sample_renewal_s": sol.makespan_s,
        "calibrator": None if cal is None else cal.as_dict(),
    }
    if cal is not None:
        info["commit_threshold_raw"] = ctx.commit_threshold if spec["commit"] else None
        info["training_calibration"] = _calibration_scores(ctx, cfg)
    return info, training, ver


def _timed(ctx: Context, cfg: dict[str, Any]) -> tuple[Any, ...]:
    spec = cfg["timed_threshold"]
    edges = np.asarray(spec["edges_s"], dtype=np.float64)
    grid = threshold_grid(spec["thresholds"])
    options: list[float | None] = [None, ctx.commit_threshold]

    def fit(weight: np.ndarray | None) -> timed_threshold.TimedThreshold:
        return timed_threshold.search(ctx.val, edges, grid, options, int(spec["rounds"]), weight)[0]

    final, training, ver = _fitted(ctx, fit, timed_threshold.apply)
    return final.as_dict(), training, ver


def uncalibrated_twin(name: str, specs: dict[str, Any]) -> str | None:
    """The raw variant with the horizon and commit of calibrated variant `name` (None for
    a raw variant or where the settings have no such twin)."""
    spec = specs[name]
    if not is_calibrated(spec):
        return None
    same = [
        k
        for k, s in specs.items()
        if not is_calibrated(s) and (s["horizon"], s["commit"]) == (spec["horizon"], spec["commit"])
    ]
    return same[0] if same else None


def _versus_twins(
    verdicts: dict[str, Any], draws: dict[str, intervals.Draws], specs: dict[str, Any], conf: float
) -> None:
    """A calibrated variant's paired difference against its raw twin, into its verdict."""
    for name in specs:
        twin = uncalibrated_twin(name, specs)
        if twin is not None:
            diff = intervals.paired(draws[name], draws[twin], conf)
            verdicts[name]["vs_uncalibrated"] = {"policy": twin, **diff}


def evaluate(
    ctx: Context, cfg: dict[str, Any], fixed: dict[str, Decisions]
) -> tuple[dict[str, Any], dict[str, Any], dict[str, intervals.Draws]]:
    """(entries by policy name, intervals of the fixed rules, bootstrap draws by rule
    name) for one model.

    `fixed`: verification decisions of the grid rules (keys "paper_rule", "cv_rule"):
    they get intervals too, and "paper_rule" is the reference of every paired difference
    (a calibrated stopping variant also has one against its raw twin).
    """
    ver, conf = ctx.ver, ctx.confidence
    fitted: dict[str, tuple[str, Any, dict[str, Any], Decisions]] = {}
    for name, spec in cfg["stopping"].items():
        info, training, decisions = _stopping(ctx, spec, cfg)
        fitted[name] = ("stopping", info, training, decisions)
    info, training, decisions = _timed(ctx, cfg)
    fitted["timed_threshold"] = ("timed_threshold", info, training, decisions)

    decisions_by_rule = {**fixed, **{k: v[3] for k, v in fitted.items()}}
    draws = {
        name: intervals.draws(ctx.weights, ver.success, code, time, ver.duration_s)
        for name, (code, time) in decisions_by_rule.items()
    }
    paper = draws["paper_rule"]
    verdicts = {
        name: {**intervals.summary(d, conf), "vs_paper_rule": intervals.paired(d, paper, conf)}
        for name, d in draws.items()
    }
    _versus_twins(verdicts, draws, cfg["stopping"], conf)
    entries = {
        name: {
            "kind": kind,
            "policy": info,
            **training,
            "verification": report(ver, *fitted[name][3]),
            "verification_intervals": verdicts[name],
        }
        for name, (kind, info, training, _) in fitted.items()
    }
    return entries, {name: verdicts[name] for name in fixed}, draws
