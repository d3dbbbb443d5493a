"""The derivation, as code: closed forms from the chains, compared with Eq. 9 and Eq. 1.

`derive_all` solves the chains of `preempt.makespan.chains` symbolically (fundamental
matrix, the paper's discrete-time recipe and the continuous-time form) and compares each
with the printed equation, as sympy expressions; `forms` gives them as strings (the
stage's metrics, the `derive` command's JSON) and `as_text` as the lines the terminal and
the results section show.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import sympy as sp

from preempt.makespan import chains as c
from preempt.makespan.solver import symbolic_absorption, symbolic_time


@dataclass(frozen=True)
class Comparison:
    """A derived closed form against the printed one."""

    name: str
    derived: sp.Expr  # discrete time, step h (the paper's chain)
    continuous: sp.Expr  # no dwell in Run
    printed: sp.Expr | None
    difference: sp.Expr | None  # printed - derived (step 1), factorised
    agrees: bool | None  # whether they are equal on the simplex sum P_X = 1


def eq9_symbolic() -> sp.Expr:
    """Eq. 9 as printed, symbolically."""
    return -(c.MTF * c.p_F + c.MTS * c.p_S + 1) / (c.p_F - 1)


def eq1_symbolic() -> sp.Expr:
    """Eq. 1 as printed, symbolically."""
    num = 1 + c.MTF * (c.p_FP + c.p_NCF) + c.MTS * (c.p_TP + c.p_NCS) + c.MTN * (c.p_FN + c.p_TN)
    return num / (1 - c.p_FN - c.p_FP - c.p_TN)


def _on_simplex(expr: sp.Expr, eliminate: sp.Symbol, others: list[sp.Symbol]) -> sp.Expr:
    return sp.factor(sp.cancel(expr.subs(eliminate, 1 - sum(others))))


def compare_reactive() -> Comparison:
    chain = c.reactive_chain()
    derived = symbolic_time(chain, step=c.STEP)
    continuous = symbolic_time(chain, step=None)
    diff = _on_simplex(eq9_symbolic() - derived.subs(c.STEP, 1), c.p_S, [c.p_F])
    return Comparison("Eq. 9 (reactive)", derived, continuous, eq9_symbolic(), diff, diff == 0)


def compare_preemptive(regime: c.Regime = c.Regime.VALID) -> Comparison:
    chain = c.preemptive_chain(regime)
    derived = symbolic_time(chain, step=c.STEP)
    continuous = symbolic_time(chain, step=None)
    if regime is not c.Regime.VALID:
        return Comparison(f"preemptive, {regime.value}", derived, continuous, None, None, None)
    others = [c.p_FN, c.p_TN, c.p_FP, c.p_NCS, c.p_NCF]
    gap = eq1_symbolic() - derived.subs(c.STEP, 1)
    agrees = _on_simplex(gap, c.p_TP, others) == 0
    diff = sp.factor(sp.cancel(gap))
    return Comparison("Eq. 1 (preemptive)", derived, continuous, eq1_symbolic(), diff, agrees)


def catastrophic_forms() -> dict[str, sp.Expr]:
    """Beyond the paper: P(success) and E[time to absorption] with unrecoverable failures."""
    chain = c.preemptive_chain(catastrophic=True)
    return {
        "p_success": symbolic_absorption(chain, "Done"),
        "time_to_absorption": symbolic_time(chain, step=c.STEP),
    }


def derive_all() -> list[Comparison]:
    """Reactive, preemptive (all four regimes)."""
    return [compare_reactive()] + [compare_preemptive(r) for r in c.Regime]


def forms() -> dict[str, dict[str, Any]]:
    """`derive_all` as JSON-ready strings (sympy's `sstr`), by comparison name."""
    return {
        cmp.name: {
            "derived": sp.sstr(cmp.derived),
            "continuous": sp.sstr(cmp.continuous),
            "printed": None if cmp.printed is None else sp.sstr(cmp.printed),
            "agrees_with_printed": cmp.agrees,
            "printed_minus_derived": None if cmp.difference is None else sp.sstr(cmp.difference),
        }
        for cmp in derive_all()
    }


def as_text(name: str, form: Mapping[str, Any]) -> str:
    """One entry of `forms()` in a few lines, for a terminal or a Markdown code block."""
    lines = [
        f"{name}",
        f"  derived (discrete, step h): t_Run = {form['derived']}",
        f"  derived (continuous):       t_Run = {form['continuous']}",
    ]
    if form["printed"] is not None:
        lines.append(f"  printed:                    t_Run = {form['printed']}")
        verdict = (
            "agrees"
            if form["agrees_with_printed"]
            else f"DISAGREES: printed - derived = {form['printed_minus_derived']}"
        )
        lines.append(f"  printed vs derived (h = 1, sum P_X = 1): {verdict}")
    return "\n".join(lines)
