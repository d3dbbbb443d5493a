"""Break-even: how good must the classifier be before preemption starts to pay?

At a task point (success rate, MTS, MTF, the classifier's rates of `preempt.makespan.rates`
and its mean decision time MTN) each axis a user controls is varied alone, the others
held: the catch rate, the false-abort rate, the undecided share, the decision time MTN,
and the task's own success rate. Along each axis the saving (reactive minus preemptive
makespan, both in the derived discrete-time form: the number the calculator says to use)
is evaluated on a fine grid; its sign changes are refined by Brent's method to the
break-even values, and the intervals where the saving is positive are where preemption
pays.

The undecided axis is the share of ALL attempts left unclassified, p_S u_S + p_F u_F
(u_S, u_F: the undecided shares of successes and of failures). It moves both shares by
one common factor, so their ratio stays the user's and the axis passes through the
user's point (setting both to one value would leave a point with different shares off
the axis, and could push catch + u_F above 1). Its range ends where either outcome's
shares reach 1 (false_abort + u_S or catch + u_F). At a point with nothing undecided the
two shares move together, equal (then the axis value is that common share). In the
derived model an undecided attempt costs what a positive one does (it runs to its end), so
with the catch and false-abort rates held the saving is the same all along this axis: the
undecided share matters only through the room it leaves those two rates (their ranges).

Degenerate inputs are said, not computed through: a saving within rounding of 0 (times
far below the step, say) counts as 0, so rounding noise gives no break-even values and an
axis along which nothing changes says so; an axis the other rates leave no room (catch
rate 1 leaves no failure undecided) says it cannot move; a false-abort rate of 1 (every
success aborted, so preemption never finishes) is refused.

`saving_grid` evaluates the same saving over arrays (broadcast), for the region figure.

Example:
  point = TaskPoint(UserRates.symmetric(0.6, 0.85, 0.10, 0.05), 20, 45, 8)
  [axis_break_even(point, a) for a in AXES]
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import pairwise
from typing import Any

import numpy as np
import numpy.typing as npt
from scipy.optimize import brentq

from preempt.makespan import formulas
from preempt.makespan.params import MakespanInputError, check_time
from preempt.makespan.rates import UserRates

#: The axes, in the order the command prints them: name -> what it is, in words.
AXES: dict[str, str] = {
    "catch_rate": "share of failures aborted, P(Neg | failure)",
    "false_abort_rate": "share of successes aborted, P(Neg | success)",
    "undecided_rate": (
        "share of all attempts left unclassified, p_S u_S + p_F u_F; the undecided shares "
        "of successes u_S and of failures u_F move by one common factor, their ratio held"
    ),
    "mtn_s": "mean time to a negative classification, s",
    "p_success": "the task's success rate per attempt",
}
#: Grid points per axis before the sign changes are refined (fine enough that two roots
#: closer than 1/400 of the range are the only ones that could be missed).
SCAN_POINTS = 401
#: A saving within this share of the reactive makespan is rounding, counted as 0.
ROUNDING = 64 * float(np.finfo(np.float64).eps)

Array = npt.NDArray[np.float64]


@dataclass(frozen=True)
class TaskPoint:
    """A task and its classifier: rates (`UserRates`) and the three mean times."""

    rates: UserRates
    mts_s: float
    mtf_s: float
    mtn_s: float

    def __post_init__(self) -> None:
        for name in ("mts_s", "mtf_s", "mtn_s"):
            check_time(name, getattr(self, name))
        if self.rates.false_abort_rate >= 1.0:
            raise MakespanInputError(
                "a false-abort rate of 1 aborts every success, so preemption never finishes "
                "the task (its makespan is infinite) and has no break-even; give a false-abort "
                "rate below 1"
            )

    def undecided_per_unit(self) -> tuple[float, float]:
        """(u_S, u_F) per unit of the undecided axis: the user's shares over their overall
        share, so the axis keeps their ratio; equal shares when nothing is undecided."""
        r = self.rates
        overall = self.value("undecided_rate")
        if overall <= 0.0:
            return 1.0, 1.0
        return r.undecided_success_rate / overall, r.undecided_failure_rate / overall

    def meaning(self, axis: str) -> str:
        """What `axis` is, in words; for the undecided axis with this point's ratio."""
        if axis != "undecided_rate":
            return AXES[axis]
        on_success, on_failure = self.undecided_per_unit()
        return (
            f"{AXES[axis]}: at axis value v, u_S = {on_success:.4g} v and u_F = "
            f"{on_failure:.4g} v (now u_S {self.rates.undecided_success_rate:.4g}, "
            f"u_F {self.rates.undecided_failure_rate:.4g})"
        )

    def value(self, axis: str) -> float:
        if axis == "undecided_rate":
            r = self.rates
            return (
                r.p_success * r.undecided_success_rate
                + (1.0 - r.p_success) * r.undecided_failure_rate
            )
        if axis == "mtn_s":
            return self.mtn_s
        return float(getattr(self.rates, axis))

    def axis_range(self, axis: str) -> tuple[float, float]:
        """The values `axis` can take with the others held (rates stay shares of 1)."""
        r = self.rates
        if axis == "catch_rate":
            return 0.0, 1.0 - r.undecided_failure_rate
        if axis == "false_abort_rate":
            return 0.0, 1.0 - r.undecided_success_rate
        if axis == "undecided_rate":
            limits = [
                (1.0 - negative) / per_unit
                for negative, per_unit in zip(
                    (r.false_abort_rate, r.catch_rate), self.undecided_per_unit(), strict=True
                )
                if per_unit > 0.0
            ]
            return 0.0, min(limits)
        if axis == "mtn_s":
            return 0.0, max(self.mts_s, self.mtf_s)
        if axis == "p_success":
            return 0.0, 1.0
        raise MakespanInputError(f"unknown break-even axis {axis!r}; use one of {list(AXES)}")

    def arrays(self, axis: str, values: npt.ArrayLike) -> dict[str, Any]:
        """The keyword arguments of `saving_grid` with `axis` set to `values`."""
        r = self.rates
        kw: dict[str, Any] = {
            "p_success": r.p_success,
            "catch_rate": r.catch_rate,
            "false_abort_rate": r.false_abort_rate,
            "undecided_success": r.undecided_success_rate,
            "undecided_failure": r.undecided_failure_rate,
            "mts_s": self.mts_s,
            "mtf_s": self.mtf_s,
            "mtn_s": self.mtn_s,
        }
        v = np.asarray(values, dtype=np.float64)
        if axis == "undecided_rate":
            on_success, on_failure = self.undecided_per_unit()
            kw["undecided_success"], kw["undecided_failure"] = on_success * v, on_failure * v
        else:
            self.axis_range(axis)  # refuses an unknown axis
            kw[axis] = v
        return kw


def saving_grid(
    p_success: npt.ArrayLike,
    catch_rate: npt.ArrayLike,
    false_abort_rate: npt.ArrayLike,
    undecided_success: npt.ArrayLike,
    undecided_failure: npt.ArrayLike,
    mts_s: npt.ArrayLike,
    mtf_s: npt.ArrayLike,
    mtn_s: npt.ArrayLike,
    step_s: float = formulas.PAPER_STEP_S,
) -> Array:
    """Reactive minus preemptive makespan (derived forms, `rates` conversion), broadcast.

    NaN where the point is not a task (a rate pair above 1, p_success 0, MTN 0) or the
    preemptive makespan is infinite (every success aborted).
    """
    ps, c, fa, us, uf, s, f, n = (
        np.asarray(a, dtype=np.float64)
        for a in (
            p_success,
            catch_rate,
            false_abort_rate,
            undecided_success,
            undecided_failure,
            mts_s,
            mtf_s,
            mtn_s,
        )
    )
    pf = 1.0 - ps
    pos_s, pos_f = 1.0 - fa - us, 1.0 - c - uf
    with np.errstate(divide="ignore", invalid="ignore"):
        preemptive = formulas.preemptive_array(
            ps * pos_s, ps * fa, pf * c, pf * pos_f, ps * us, pf * uf, s, f, n, step_s
        )
        reactive = formulas.reactive_array(ps, s, f, step_s)
        saved = reactive - preemptive
    ok = (pos_s >= -1e-12) & (pos_f >= -1e-12) & (ps > 0) & (n > 0) & np.isfinite(saved)
    return np.where(ok, saved, np.nan)


@dataclass(frozen=True)
class AxisResult:
    """One axis: where it is now, its range, the break-even values, where preemption pays."""

    axis: str
    meaning: str
    value: float
    low: float
    high: float
    saving_now_s: float
    break_even: list[float]
    pays_on: list[tuple[float, float]]
    flat: bool = False  # the saving is within rounding of 0 all along the axis

    def as_dict(self) -> dict[str, Any]:
        return {
            "meaning": self.meaning,
            "value": self.value,
            "range": [self.low, self.high],
            "saving_now_s": self.saving_now_s,
            "break_even": self.break_even,
            "pays_on": [list(i) for i in self.pays_on],
            "verdict": self.verdict(),
        }

    def verdict(self) -> str:
        """Where preemption pays along this axis, in words."""
        if self.low == self.high:
            pays = "pays" if self.saving_now_s > 0 else "does not pay"
            return (
                f"{self.axis} cannot move from {self.low:.4g}: the other rates held leave it no "
                f"room; there preemption {pays} ({self.saving_now_s:+.4g} s)"
            )
        if self.flat:
            return (
                f"{self.axis} makes no difference: the saving is within rounding of 0 over "
                f"[{self.low:.4g}, {self.high:.4g}] (times far below the step?)"
            )
        if not self.pays_on:
            return f"never pays for {self.axis} in [{self.low:.4g}, {self.high:.4g}]"
        parts = []
        for lo, hi in self.pays_on:
            at_low, at_high = lo <= self.low, hi >= self.high
            if at_low and at_high:
                return f"pays over the whole range [{self.low:.4g}, {self.high:.4g}]"
            if at_high:
                parts.append(f"above {lo:.4g}")
            elif at_low:
                parts.append(f"below {hi:.4g}")
            else:
                parts.append(f"between {lo:.4g} and {hi:.4g}")
        return "pays for " + self.axis + " " + " or ".join(parts)


def axis_break_even(
    point: TaskPoint, axis: str, step_s: float = formulas.PAPER_STEP_S
) -> AxisResult:
    """Scan `axis` over its range, refine each sign change of the saving (module doc)."""
    lo, hi = point.axis_range(axis)
    x = np.linspace(lo, hi, SCAN_POINTS)
    y = _snapped(point, axis, x, step_s)

    def saving(v: float) -> float:
        return float(saving_grid(**point.arrays(axis, v), step_s=step_s))

    roots = _sign_changes(x, y, saving)
    now = point.value(axis)
    return AxisResult(
        axis=axis,
        meaning=point.meaning(axis),
        value=now,
        low=float(lo),
        high=float(hi),
        saving_now_s=float(_snapped(point, axis, np.array([now]), step_s)[0]),
        break_even=roots,
        pays_on=_positive_runs(x, y, roots),
        flat=bool(np.isfinite(y).any() and (y[np.isfinite(y)] == 0.0).all()),
    )


def _snapped(point: TaskPoint, axis: str, x: Array, step_s: float) -> Array:
    """The saving along `axis` at `x`, 0 where it is within rounding of 0 (`ROUNDING`)."""
    kw = point.arrays(axis, x)
    y = saving_grid(**kw, step_s=step_s)
    with np.errstate(divide="ignore", invalid="ignore"):
        scale = np.abs(formulas.reactive_array(kw["p_success"], kw["mts_s"], kw["mtf_s"], step_s))
    return np.where(np.abs(y) <= ROUNDING * scale, 0.0, y)


def _sign_changes(x: Array, y: Array, saving: Any) -> list[float]:
    """Where the snapped saving `y` changes sign: refined by Brent's method between two
    neighbouring points, the middle of a run of zeros between opposite signs; never
    across a point where the saving is undefined."""
    roots: list[float] = []
    nonzero = np.flatnonzero(np.isfinite(y) & (y != 0.0))
    for i, j in pairwise(nonzero):
        if y[i] * y[j] > 0 or not np.isfinite(y[i : j + 1]).all():
            continue
        if j == i + 1:
            roots.append(float(brentq(saving, x[i], x[j], xtol=1e-12)))
        else:
            roots.append(float((x[i + 1] + x[j - 1]) / 2))
    return roots


def _positive_runs(x: Array, y: Array, roots: list[float]) -> list[tuple[float, float]]:
    """Intervals of `x` where `y` > 0, with their ends at the refined roots."""
    edges = sorted({float(x[0]), float(x[-1]), *roots})
    out: list[tuple[float, float]] = []
    for a, b in pairwise(edges):
        inside = (x > a) & (x < b) & np.isfinite(y)
        probe = y[inside] if inside.any() else y[np.argmin(np.abs(x - (a + b) / 2))][None]
        probe = probe[np.isfinite(probe)]
        if probe.size and np.median(probe) > 0:
            if out and out[-1][1] == a:
                out[-1] = (out[-1][0], b)
            else:
                out.append((a, b))
    return out


def break_even_all(point: TaskPoint, step_s: float = formulas.PAPER_STEP_S) -> list[AxisResult]:
    """`axis_break_even` along every axis of `AXES`, in order."""
    return [axis_break_even(point, axis, step_s) for axis in AXES]
