"""Calibrated failure probabilities: fitted on out-of-fold traces, judged by Brier and ECE.

The makespan-optimal stopping rule weighs P(failure) against expected remaining times,
so it needs probabilities that mean what they say; the networks' softmax outputs are
not shown to (and MiniRocket's are a sigmoid of a ridge score, not a probability at
all). A calibrator maps a model's P(failure) per window to a calibrated one, fitted on
the out-of-fold traces of `preempt.training.crossfit` (windows of training attempts the
model never saw), never on the verification experiments; the zoo's calibrated stopping
policies fit theirs on the policies' training traces, fold by fold
(`preempt.analysis.policies`).

Methods (`fit(method=...)`), all monotone in the raw score so a model's ranking of
windows is kept:
- `temperature`: sigmoid(z / T) with z = logit P(failure) (one parameter, for nets
  that rank well but are over- or under-confident);
- `platt`: sigmoid(a z + b) (logistic on the score: what a ridge score needs);
- `isotonic`: the weighted isotonic regression of the label on P(failure), piecewise
  linear between its knots (sklearn's, clipped to [0, 1]);
- `identity`: the raw probabilities (the baseline every table shows).

Labels and weights: a window's label is its attempt's outcome (1 = failure), as in
training. `weighting="attempt"` gives each window 1 / (its attempt's windows), so every
attempt counts once whatever its length (failures run longer and would dominate);
`"window"` weighs windows equally. Attempt level: an attempt's score is the mean
P(failure) over its windows (the training metrics' `attempt_*`).

Scores (`scores`): Brier score, log loss and the expected calibration error (ECE: the
weighted mean |mean P - observed failure rate| over equal-width bins of P(failure)),
at window and attempt level, and the reliability-diagram data per bin. In-sample
calibration flatters itself, so `cross_calibrate` fits the calibrator of each fold on
the other folds' traces and applies it to the held-out fold: the calibrated scores a
table shows are out-of-fold twice over.

API for the stopping policy::

    cal = calibration.fit(p_fail, y, method="isotonic", weight=w)   # -> Calibrator
    p = cal.apply(p_fail)                 # calibrated P(failure), same shape
    probs = cal.apply_probs(traces.probs) # (M, 2) [P(success), P(failure)], for Traces
    cal.as_dict() / calibration.from_dict(d)  # JSON persistence (no pickle)
    y, w = calibration.window_labels(traces, "attempt")  # labels and weights of Traces
    cal = calibration.fit_traces(traces, "temperature", attempts=keep)  # keep: (n,) bool
    calibration.calibrated_traces(traces, cal)           # Traces with calibrated probs
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from scipy.optimize import minimize
from sklearn.isotonic import IsotonicRegression

from preempt.analysis.select import Traces

#: the methods `fit` knows, in table order
METHODS = ("identity", "temperature", "platt", "isotonic")
WEIGHTINGS = ("attempt", "window")
#: probabilities are clipped to [EPS, 1 - EPS] before a logit (float32 softmax saturates)
EPS = 1e-7


def logit(p: np.ndarray) -> np.ndarray:
    """log(p / (1 - p)), with p clipped to [EPS, 1 - EPS]."""
    q = np.clip(np.asarray(p, dtype=np.float64), EPS, 1.0 - EPS)
    return np.log(q) - np.log1p(-q)


def sigmoid(z: np.ndarray) -> np.ndarray:
    """1 / (1 + exp(-z)), without overflow warnings."""
    return 0.5 * (1.0 + np.tanh(0.5 * np.asarray(z, dtype=np.float64)))


@dataclass(frozen=True)
class Calibrator:
    """A fitted map from raw to calibrated P(failure) (see the module docstring)."""

    method: str
    slope: float = 1.0  # temperature / platt: sigmoid(slope * logit(p) + intercept)
    intercept: float = 0.0
    knots_x: tuple[float, ...] = field(default=())  # isotonic: np.interp knots
    knots_y: tuple[float, ...] = field(default=())

    def apply(self, p_fail: np.ndarray) -> np.ndarray:
        """Calibrated P(failure) of raw `p_fail` (any shape; NaN stays NaN)."""
        p = np.asarray(p_fail, dtype=np.float64)
        if self.method == "identity":
            return p.copy()
        if self.method == "isotonic":
            return np.interp(p, self.knots_x, self.knots_y)
        out = sigmoid(self.slope * logit(p) + self.intercept)
        return np.where(np.isnan(p), np.nan, out)

    def apply_probs(self, probs: np.ndarray) -> np.ndarray:
        """(M, 2) [P(success), P(failure)] with column 1 calibrated, column 0 its complement."""
        p = self.apply(np.asarray(probs, dtype=np.float64)[:, 1])
        return np.column_stack([1.0 - p, p])

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready parameters (`from_dict` reads them back)."""
        return {
            "method": self.method,
            "slope": self.slope,
            "intercept": self.intercept,
            "knots_x": list(self.knots_x),
            "knots_y": list(self.knots_y),
        }


def from_dict(d: dict[str, Any]) -> Calibrator:
    """The calibrator `Calibrator.as_dict` wrote."""
    if d.get("method") not in METHODS:
        raise ValueError(f"calibrator method {d.get('method')!r}: one of {METHODS}")
    return Calibrator(
        method=str(d["method"]),
        slope=float(d["slope"]),
        intercept=float(d["intercept"]),
        knots_x=tuple(float(x) for x in d["knots_x"]),
        knots_y=tuple(float(y) for y in d["knots_y"]),
    )


def _weights(y: np.ndarray, weight: np.ndarray | None) -> np.ndarray:
    w = np.ones(y.shape) if weight is None else np.asarray(weight, dtype=np.float64)
    if w.shape != y.shape or (w < 0).any() or not w.sum() > 0:
        raise ValueError("weights: one non-negative weight per label, not all zero")
    return w


def _logistic(z: np.ndarray, y: np.ndarray, w: np.ndarray, with_intercept: bool) -> np.ndarray:
    """(slope, intercept) minimising the weighted log loss of sigmoid(slope z + intercept)."""

    def loss(theta: np.ndarray) -> tuple[float, np.ndarray]:
        a, b = theta[0], theta[1] if with_intercept else 0.0
        s = a * z + b
        # log(1 + e^s) - y s, stably; its gradient is (sigmoid(s) - y)
        value = float(w @ (np.logaddexp(0.0, s) - y * s))
        r = w * (sigmoid(s) - y)
        grad = np.array([r @ z, r.sum()]) if with_intercept else np.array([r @ z])
        return value, grad

    start = np.array([1.0, 0.0]) if with_intercept else np.array([1.0])
    result = minimize(loss, start, jac=True, method="L-BFGS-B")
    a = float(result.x[0])
    return np.array([a, float(result.x[1]) if with_intercept else 0.0])


def fit(
    p_fail: np.ndarray, y: np.ndarray, method: str, weight: np.ndarray | None = None
) -> Calibrator:
    """The `method` calibrator of raw P(failure) `p_fail` against labels `y` (1 = failure)."""
    if method not in METHODS:
        raise ValueError(f"calibration method {method!r}: one of {METHODS}")
    p = np.asarray(p_fail, dtype=np.float64).reshape(-1)
    labels = np.asarray(y, dtype=np.float64).reshape(-1)
    if p.shape != labels.shape:
        raise ValueError("one label per probability")
    keep = ~np.isnan(p)
    p, labels = p[keep], labels[keep]
    w = _weights(labels, None if weight is None else np.asarray(weight).reshape(-1)[keep])
    if method == "identity":
        return Calibrator("identity")
    if method == "isotonic":
        iso = IsotonicRegression(y_min=0.0, y_max=1.0, out_of_bounds="clip")
        iso.fit(p, labels, sample_weight=w)
        return Calibrator(
            "isotonic",
            knots_x=tuple(float(x) for x in iso.X_thresholds_),
            knots_y=tuple(float(v) for v in iso.y_thresholds_),
        )
    a, b = _logistic(logit(p), labels, w, with_intercept=method == "platt")
    return Calibrator(method, slope=a, intercept=b)


# ---- scores -----------------------------------------------------------------------------


def brier(p: np.ndarray, y: np.ndarray, weight: np.ndarray | None = None) -> float:
    """Weighted mean squared error of P(failure) against the label."""
    y = np.asarray(y, dtype=np.float64)
    w = _weights(y, weight)
    return float(w @ (np.asarray(p, dtype=np.float64) - y) ** 2 / w.sum())


def log_loss(p: np.ndarray, y: np.ndarray, weight: np.ndarray | None = None) -> float:
    """Weighted mean negative log-likelihood (p clipped to [EPS, 1 - EPS])."""
    y = np.asarray(y, dtype=np.float64)
    w = _weights(y, weight)
    q = np.clip(np.asarray(p, dtype=np.float64), EPS, 1.0 - EPS)
    return float(-(w @ (y * np.log(q) + (1.0 - y) * np.log1p(-q))) / w.sum())


def reliability(
    p: np.ndarray, y: np.ndarray, weight: np.ndarray | None = None, bins: int = 10
) -> dict[str, list[float | None]]:
    """Reliability-diagram data: per equal-width bin of P(failure), its edges, weight
    share, mean P and observed failure rate (None where the bin is empty)."""
    if bins < 1:
        raise ValueError("bins must be >= 1")
    p = np.asarray(p, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    w = _weights(y, weight)
    edges = np.linspace(0.0, 1.0, bins + 1)
    which = np.clip(np.searchsorted(edges, p, side="right") - 1, 0, bins - 1)
    mass = np.bincount(which, weights=w, minlength=bins)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean_p = np.bincount(which, weights=w * p, minlength=bins) / mass
        rate = np.bincount(which, weights=w * y, minlength=bins) / mass
    empty = mass == 0
    return {
        "edges": [float(e) for e in edges],
        "weight": [float(m / w.sum()) for m in mass],
        "mean_p": [None if e else float(v) for e, v in zip(empty, mean_p, strict=True)],
        "observed": [None if e else float(v) for e, v in zip(empty, rate, strict=True)],
    }


def ece(p: np.ndarray, y: np.ndarray, weight: np.ndarray | None = None, bins: int = 10) -> float:
    """Expected calibration error: weighted mean |mean P - observed rate| over the bins."""
    r = reliability(p, y, weight, bins)
    gaps = [
        share * abs(m - o)
        for share, m, o in zip(r["weight"], r["mean_p"], r["observed"], strict=True)
        if m is not None and o is not None
    ]
    return float(sum(gaps))


def window_labels(traces: Traces, weighting: str = "attempt") -> tuple[np.ndarray, np.ndarray]:
    """(label (M,), weight (M,)) of every trace window: its attempt's outcome, 1 = failure;
    weights per `weighting` (module docstring)."""
    if weighting not in WEIGHTINGS:
        raise ValueError(f"weighting {weighting!r}: one of {WEIGHTINGS}")
    lengths = traces.lengths
    y = np.repeat((~np.asarray(traces.success, dtype=bool)).astype(np.float64), lengths)
    if weighting == "window":
        return y, np.ones(y.shape)
    per = np.where(lengths > 0, 1.0 / np.maximum(lengths, 1), 0.0)
    return y, np.repeat(per, lengths)


def attempt_scores(traces: Traces, p_fail: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(mean P(failure) per attempt, label per attempt) of the attempts with a window."""
    lengths = traces.lengths
    has = lengths > 0
    owner = np.repeat(np.arange(traces.n), lengths)
    sums = np.bincount(owner, weights=np.asarray(p_fail, dtype=np.float64), minlength=traces.n)
    mean = sums[has] / lengths[has]
    return mean, (~np.asarray(traces.success, dtype=bool)[has]).astype(np.float64)


def scores(
    traces: Traces, p_fail: np.ndarray, weighting: str = "attempt", bins: int = 10
) -> dict[str, Any]:
    """Brier, log loss, ECE and reliability data of `p_fail` (M,) on `traces`' windows
    (`window`) and of the attempts' mean P(failure) (`attempt`)."""
    y, w = window_labels(traces, weighting)
    p = np.asarray(p_fail, dtype=np.float64)
    mean, labels = attempt_scores(traces, p)
    out: dict[str, Any] = {}
    for level, (pp, yy, ww) in {"window": (p, y, w), "attempt": (mean, labels, None)}.items():
        out[level] = {
            "brier": brier(pp, yy, ww),
            "log_loss": log_loss(pp, yy, ww),
            "ece": ece(pp, yy, ww, bins),
            "reliability": reliability(pp, yy, ww, bins),
        }
    return out


def fit_traces(
    traces: Traces, method: str, weighting: str = "attempt", attempts: np.ndarray | None = None
) -> Calibrator:
    """The `method` calibrator of `traces`' windows, fitted only on the windows of the
    attempts `attempts` selects ((n,) bool; None: all), so a fold can be left out."""
    y, w = window_labels(traces, weighting)
    p = np.asarray(traces.probs, dtype=np.float64)[:, 1]
    if attempts is not None:
        keep = np.asarray(attempts, dtype=bool)
        if keep.shape != (traces.n,):
            raise ValueError("one selection flag per attempt")
        rows = np.repeat(keep, traces.lengths)
        p, y, w = p[rows], y[rows], w[rows]
    return fit(p, y, method, w)


def cross_calibrate(
    traces: Traces, fold: np.ndarray, method: str, weighting: str = "attempt"
) -> np.ndarray:
    """Out-of-fold calibrated P(failure) (M,): each fold's windows calibrated by a
    calibrator fitted on the other folds' windows (`fold` (n,): each attempt's fold)."""
    fold = np.asarray(fold, dtype=np.int64)
    if fold.shape != (traces.n,):
        raise ValueError("one fold per attempt")
    p = np.asarray(traces.probs, dtype=np.float64)[:, 1]
    window_fold = np.repeat(fold, traces.lengths)
    out = np.full(p.shape, np.nan)
    for f in np.unique(fold):
        held = window_fold == f
        out[held] = fit_traces(traces, method, weighting, fold != f).apply(p[held])
    return out


def calibrated_traces(traces: Traces, cal: Calibrator) -> Traces:
    """`traces` with calibrated probabilities (what the rule search and policy then read)."""
    return replace(traces, probs=cal.apply_probs(traces.probs))
