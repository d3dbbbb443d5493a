"""Closed forms of the expected makespan: the paper's equations as printed, and as derived.

`eq9_printed` and `eq1_printed` transcribe Eq. 9 (`closeRawTime`) and Eq. 1
(`closeExpTime`) exactly as printed. `reactive_makespan` and `preemptive_makespan` are
the closed forms of the chains in `preempt.makespan.chains`; the tests check each of them
symbolically against the fundamental-matrix solution of its chain and numerically against
`preempt.makespan.solver.solve`, so they are derivations, not transcriptions.

Derivation in one line: an episode is a geometric number of attempts with success
probability p_succ per attempt; each attempt costs one step `step_s` in Run plus the mean
dwell of its outcome, so E[makespan] = (step + sum_X P_X * cost_X) / p_succ. The
continuous-time form is `step_s=0`.

Every array function broadcasts (numpy), for sweeps; the `*_makespan` functions take
checked parameter objects.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from preempt.makespan.params import (
    MakespanInputError,
    PreemptiveParams,
    ReactiveParams,
    check_time,
)

ArrayLike = npt.ArrayLike
#: The paper's discrete time step: "1" in the numerators of Eq. 1 and Eq. 9 (seconds).
PAPER_STEP_S = 1.0


def eq9_printed(p_s: ArrayLike, p_f: ArrayLike, mts: ArrayLike, mtf: ArrayLike) -> np.ndarray:
    """Eq. 9 exactly as printed: -(MTF P_F + MTS P_S + 1) / (P_F - 1)."""
    p_s, p_f, mts, mtf = (np.asarray(a, dtype=float) for a in (p_s, p_f, mts, mtf))
    return -(mtf * p_f + mts * p_s + 1.0) / (p_f - 1.0)


def eq1_printed(
    p_tp: ArrayLike,
    p_fn: ArrayLike,
    p_tn: ArrayLike,
    p_fp: ArrayLike,
    p_ncs: ArrayLike,
    p_ncf: ArrayLike,
    mts: ArrayLike,
    mtf: ArrayLike,
    mtn: ArrayLike,
) -> np.ndarray:
    """Eq. 1 exactly as printed.

    (1 + MTF (P_FP + P_NCF) + MTS (P_TP + P_NCS) + MTN (P_FN + P_TN)) / (1 - P_FN - P_FP - P_TN)
    """
    a = [np.asarray(x, dtype=float) for x in (p_tp, p_fn, p_tn, p_fp, p_ncs, p_ncf, mts, mtf, mtn)]
    tp, fn, tn, fp, ncs, ncf, s, f, n = a
    return (1.0 + f * (fp + ncf) + s * (tp + ncs) + n * (fn + tn)) / (1.0 - fn - fp - tn)


def reactive_array(
    p_s: ArrayLike, mts: ArrayLike, mtf: ArrayLike, step_s: ArrayLike = PAPER_STEP_S
) -> np.ndarray:
    """Derived reactive makespan (step + P_S MTS + P_F MTF) / P_S with P_F = 1 - P_S."""
    p_s, mts, mtf, step = (np.asarray(a, dtype=float) for a in (p_s, mts, mtf, step_s))
    return (step + p_s * mts + (1.0 - p_s) * mtf) / p_s


def preemptive_array(
    p_tp: ArrayLike,
    p_fn: ArrayLike,
    p_tn: ArrayLike,
    p_fp: ArrayLike,
    p_ncs: ArrayLike,
    p_ncf: ArrayLike,
    mts: ArrayLike,
    mtf: ArrayLike,
    mtn: ArrayLike,
    step_s: ArrayLike = PAPER_STEP_S,
    apply_validity: bool = True,
) -> np.ndarray:
    """Derived preemptive makespan, with the validity conditions applied elementwise.

    `apply_validity=False` evaluates Eq. 1's own chain (TN and FN restart after MTN)
    whatever MTN is: the like-for-like comparison with the printed equation.

    TN costs MTN, or MTF where MTN >= MTF; FN costs MTN and restarts, or (MTN >= MTS)
    costs MTS and ends the episode. Where both conditions hold this is
    (step + MTS (TP + NCS) + MTN (FN + TN) + MTF (FP + NCF)) / (TP + NCS).
    """
    a = [
        np.asarray(x, dtype=float)
        for x in (p_tp, p_fn, p_tn, p_fp, p_ncs, p_ncf, mts, mtf, mtn, step_s)
    ]
    tp, fn, tn, fp, ncs, ncf, s, f, n, step = a
    fn_averted = (n >= s) if apply_validity else np.zeros(np.broadcast(n, s).shape, bool)
    tn_cost = np.where(n >= f, f, n) if apply_validity else n
    fn_cost = np.where(fn_averted, s, n)
    p_succ = tp + ncs + np.where(fn_averted, fn, 0.0)
    numerator = step + s * (tp + ncs) + fn * fn_cost + tn * tn_cost + f * (fp + ncf)
    return numerator / p_succ


def reactive_makespan(p: ReactiveParams, step_s: float = PAPER_STEP_S) -> float:
    """Expected reactive makespan in seconds (`step_s=0`: continuous time)."""
    check_time("step_s", step_s, allow_zero=True)
    return float(reactive_array(p.p_success, p.mts_s, p.mtf_s, step_s))


def preemptive_makespan(
    p: PreemptiveParams, step_s: float = PAPER_STEP_S, apply_validity: bool = True
) -> float:
    """Expected preemptive makespan in seconds (`step_s=0`: continuous time).

    `apply_validity=False`: Eq. 1's own chain, ignoring the validity conditions.
    """
    check_time("step_s", step_s, allow_zero=True)
    if (p.mtn_s < p.mts_s or not apply_validity) and p.p_tp + p.p_ncs <= 0:
        raise MakespanInputError(
            "p_tp + p_ncs = 0 with MTN < MTS: every success is aborted (FN) and no "
            "episode ends; the makespan is infinite"
        )
    return float(
        preemptive_array(
            p.p_tp,
            p.p_fn,
            p.p_tn,
            p.p_fp,
            p.p_ncs,
            p.p_ncf,
            p.mts_s,
            p.mtf_s,
            p.mtn_s,
            step_s,
            apply_validity,
        )
    )


def eq9_printed_for(p: ReactiveParams) -> float:
    """Eq. 9 as printed, evaluated at `p` (P_F = 1 - P_S)."""
    return float(eq9_printed(p.p_success, p.p_fail, p.mts_s, p.mtf_s))


def eq1_printed_for(p: PreemptiveParams) -> float:
    """Eq. 1 as printed, evaluated at `p` (ignores the validity conditions, as printed)."""
    return float(
        eq1_printed(p.p_tp, p.p_fn, p.p_tn, p.p_fp, p.p_ncs, p.p_ncf, p.mts_s, p.mtf_s, p.mtn_s)
    )


def expected_attempts_preemptive(p: PreemptiveParams) -> float:
    """Expected attempts per episode (visits of Run): 1 / P(the episode ends this attempt)."""
    fn_averted = p.mtn_s >= p.mts_s
    return 1.0 / (p.p_tp + p.p_ncs + (p.p_fn if fn_averted else 0.0))
