"""Every decision policy of the zoo on one model's traces: fitted on training, judged once.

Policies beside the paper's fixed rule and the CV-selected (θ, δ) of
`preempt.analysis.select` (params `zoo.policies`):
- `stopping` variants (`preempt.analysis.stopping`): the makespan-optimal rule
  (`horizon: any`) and issue 17's inequality (`horizon: end`), each with or without the
  paper's commit on Pos (`commit: true`: P(success) above the rule's threshold ends the
  watching). V is the fixed point on the training traces, the durations are the training
  experiment's attempts;
- the same `stopping` variants on calibrated P(failure) (`calibrated: true`): a
  calibrator (`preempt.analysis.calibration`, params `zoo.policies.calibration`; method
  `auto` = the candidate of lowest cross-fitted Brier score) fitted on the training
  traces' windows, then the rule on the calibrated traces. Their commit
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
difference against the paper's rule (`preempt.analysis.intervals`); the same per
recording day (`per_day`, `preempt.analysis.days`) where the context has the days.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from preempt.analysis import calibration, days, intervals, stopping, timed_threshold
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
    # (B, n_val) bootstrap of the training attempts: intervals of the out-of-fold scores
    train_weights: np.ndarray | None = None
    # the verification attempts by recording day, each with its own bootstrap (none: no
    # per-day verdicts)
    by_day: tuple[days.Day, ...] = ()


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
    """(final policy, training numbers, verification decisions) of one policy family;
    the pooled out-of-fold decisions ride along as training["_oof"] (`evaluate` takes
    them out)."""
    oof = stopping.out_of_fold(ctx.val, ctx.fold, lambda w: apply(fit(w), ctx.val))
    final = fit(None)
    training = {
        "cv_makespan_s": stopping.makespan(*oof, ctx.val, None, "eq1"),
        "cv_renewal_s": stopping.makespan(*oof, ctx.val, None, "renewal"),
        "training_validation": report(ctx.val, *apply(final, ctx.val)),
        "_oof": oof,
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


#: `zoo.policies.calibration.method` that chooses among the candidates
AUTO = "auto"


class Calibrate:
    """The calibrated variants' calibrator of the training attempts of weight > 0 (None:
    all), memoised: every calibrated variant of a model shares each fold's calibrator.

    Params `zoo.policies.calibration`: `method` is one of `calibration.METHODS`, or
    `auto`: the one of `candidates` with the lowest cross-fitted Brier score
    (`choose_method`) on those same attempts, with the folds among them, so a fold's
    choice, like its calibrator, never sees the fold.
    """

    def __init__(self, ctx: Context, settings: dict[str, Any]) -> None:
        self.ctx, self.method = ctx, str(settings["method"])
        self.weighting = str(settings["weighting"])
        self.candidates = [str(m) for m in settings.get("candidates", [])]
        if self.method == AUTO and not self.candidates:
            raise ValueError("zoo.policies.calibration: method auto needs candidates")
        self._memo: dict[bytes | None, tuple[calibration.Calibrator, dict[str, float]]] = {}

    def __call__(self, weight: np.ndarray | None) -> calibration.Calibrator:
        return self.fit(weight)[0]

    def fit(self, weight: np.ndarray | None) -> tuple[calibration.Calibrator, dict[str, float]]:
        """(calibrator, Brier score per candidate; {} for a fixed method)."""
        key = None if weight is None else np.asarray(weight, dtype=np.float64).tobytes()
        if key not in self._memo:
            keep = None if weight is None else np.asarray(weight) > 0
            method, briers = self.method, {}
            if method == AUTO:
                method, briers = choose_method(
                    self.ctx.val, self.ctx.fold, keep, self.candidates, self.weighting
                )
            cal = calibration.fit_traces(self.ctx.val, method, self.weighting, keep)
            self._memo[key] = (cal, briers)
        return self._memo[key]

    def out_of_fold(self) -> np.ndarray:
        """Each training window's P(failure) calibrated by its fold's calibrator."""
        p = np.asarray(self.ctx.val.probs, dtype=np.float64)[:, 1]
        window_fold = np.repeat(self.ctx.fold, self.ctx.val.lengths)
        out = np.full(p.shape, np.nan)
        for f in np.unique(self.ctx.fold):
            held = window_fold == f
            out[held] = self((self.ctx.fold != f).astype(np.float64)).apply(p[held])
        return out


def choose_method(
    traces: Traces,
    fold: np.ndarray,
    keep: np.ndarray | None,
    candidates: list[str],
    weighting: str = "attempt",
) -> tuple[str, dict[str, float]]:
    """(method, Brier per method) of the candidate with the lowest cross-fitted window
    Brier score on the attempts `keep` selects (None: all), each of their folds
    calibrated by a calibrator fitted on their other folds (ties: the first candidate).
    Brier is a proper score, so it rewards calibration, not only ranking."""
    index = np.arange(traces.n) if keep is None else np.flatnonzero(keep)
    sub, sub_fold = traces.subset(index), np.asarray(fold)[index]
    if np.unique(sub_fold).size < 2:
        raise ValueError(
            "zoo.policies.calibration.method auto: choosing within a fold's training attempts "
            "needs >= 3 folds (zoo.selection.folds, zoo.crossfit.folds), or set a fixed method"
        )
    y, w = calibration.window_labels(sub, weighting)
    briers = {}
    for method in candidates:
        p = calibration.cross_calibrate(sub, sub_fold, method, weighting)
        ok = ~np.isnan(p)
        briers[method] = calibration.brier(p[ok], y[ok], w[ok])
    return min(candidates, key=lambda m: briers[m]), briers


def stopping_fit(
    ctx: Context,
    spec: dict[str, Any],
    cfg: dict[str, Any],
    calibrate: Calibrate | None = None,
) -> Callable[[np.ndarray | None], StoppingFit]:
    """The fit of one stopping variant on the training attempts of weight > 0 (None:
    all): a calibrated variant's calibrator (`calibrate`, default one from
    `cfg["calibration"]`) sees only those attempts' windows, as its rule sees only their
    decisions and durations."""
    if is_calibrated(spec) and calibrate is None:
        calibrate = Calibrate(ctx, cfg["calibration"])

    def fit(weight: np.ndarray | None) -> StoppingFit:
        cal = calibrate(weight) if is_calibrated(spec) and calibrate is not None else None
        settings = _settings(ctx, spec, cfg, cal)
        solution = stopping.solve(_read(ctx.val, cal), _durations(ctx, weight), settings, weight)
        return StoppingFit(cal, solution)

    return fit


def _calibration_scores(ctx: Context, calibrate: Calibrate) -> dict[str, Any]:
    """Window Brier and ECE of the training traces, raw and calibrated out of fold (each
    fold by the calibrator its stopping fit uses), and the method choice's Brier scores."""
    p_cal = calibrate.out_of_fold()
    y, w = calibration.window_labels(ctx.val, calibrate.weighting)
    p_raw = ctx.val.probs[:, 1]
    keep = ~np.isnan(p_raw)
    return {
        "brier_window_raw": calibration.brier(p_raw[keep], y[keep], w[keep]),
        "brier_window_oof": calibration.brier(p_cal[keep], y[keep], w[keep]),
        "ece_window_raw": calibration.ece(p_raw[keep], y[keep], w[keep]),
        "ece_window_oof": calibration.ece(p_cal[keep], y[keep], w[keep]),
        "method": calibrate.method,
        "choice_brier_window": calibrate.fit(None)[1] or None,
    }


def _stopping(
    ctx: Context, spec: dict[str, Any], cfg: dict[str, Any], calibrate: Calibrate
) -> tuple[Any, ...]:
    fit = stopping_fit(ctx, spec, cfg, calibrate)
    final, training, ver = _fitted(ctx, fit, StoppingFit.decide)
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
        info["training_calibration"] = _calibration_scores(ctx, calibrate)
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
    ctx: Context,
    cfg: dict[str, Any],
    fixed: dict[str, Decisions],
    fixed_training: dict[str, Decisions] | None = None,
) -> tuple[
    dict[str, Any], dict[str, Any], dict[str, intervals.Draws], dict[str, Any], days.DayDraws
]:
    """(entries by policy name, intervals of the fixed rules, verification bootstrap
    draws by rule name, training bootstrap draws of the out-of-fold decisions by rule
    name ({} without `ctx.train_weights`), verification draws per rule and recording day
    (each rule {} without `ctx.by_day`)) for one model.

    `fixed`: verification decisions of the grid rules (keys "paper_rule", "cv_rule"):
    they get intervals too, and "paper_rule" is the reference of every paired difference
    (a calibrated stopping variant also has one against its raw twin);
    `fixed_training`: their out-of-fold decisions on the training traces.
    """
    ver, conf = ctx.ver, ctx.confidence
    fitted: dict[str, tuple[str, Any, dict[str, Any], Decisions]] = {}
    calibrate = Calibrate(ctx, cfg["calibration"])
    for name, spec in cfg["stopping"].items():
        info, training, decisions = _stopping(ctx, spec, cfg, calibrate)
        fitted[name] = ("stopping", info, training, decisions)
    info, training, decisions = _timed(ctx, cfg)
    fitted["timed_threshold"] = ("timed_threshold", info, training, decisions)

    oof = {**(fixed_training or {}), **{k: v[2].pop("_oof") for k, v in fitted.items()}}
    train_draws = _training_draws(ctx, oof)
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
    day_draws = days.draws(list(ctx.by_day), ver.success, ver.duration_s, decisions_by_rule)
    if ctx.by_day:
        per_day = days.verdicts(day_draws, days.attempts(list(ctx.by_day)), conf)
        for name, by_day in per_day.items():
            verdicts[name]["per_day"] = by_day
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
    return entries, {name: verdicts[name] for name in fixed}, draws, train_draws, day_draws


def _training_draws(ctx: Context, oof: dict[str, Decisions]) -> dict[str, intervals.Draws]:
    """Bootstrap draws of each rule's out-of-fold decisions on the training traces."""
    if ctx.train_weights is None:
        return {}
    val = ctx.val
    return {
        name: intervals.draws(ctx.train_weights, val.success, code, time, val.duration_s)
        for name, (code, time) in oof.items()
    }
