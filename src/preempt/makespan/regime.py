"""Which chain the validity conditions of Eq. 1 select, from three mean times.

Kept apart from `chains` (which builds the chains in SymPy) so that the calculator's
numeric path reads the regime without importing SymPy; `chains` re-exports both names.
"""

from __future__ import annotations

import enum


class Regime(enum.StrEnum):
    """Which chain the validity conditions of Eq. 1 select."""

    VALID = "valid"  # MTN < MTF and MTN < MTS: Eq. 1's chain
    MTN_GE_MTF = "mtn_ge_mtf"  # TN costs MTF
    MTN_GE_MTS = "mtn_ge_mts"  # FN restarts averted
    BOTH = "both"  # the predictor has no effect


def regime_of(mts_s: float, mtf_s: float, mtn_s: float) -> Regime:
    """The paper's conditions (strict: Eq. 1 holds for MTN < MTF and MTN < MTS)."""
    ge_mtf, ge_mts = mtn_s >= mtf_s, mtn_s >= mts_s
    if ge_mtf and ge_mts:
        return Regime.BOTH
    if ge_mtf:
        return Regime.MTN_GE_MTF
    if ge_mts:
        return Regime.MTN_GE_MTS
    return Regime.VALID
