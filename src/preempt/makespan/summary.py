"""Every form of the makespan at one point, as the calculator answers: a JSON-ready dict.

`reactive_summary` and `preemptive_summary` put the printed equation, the derived
discrete-time form (step `step_s` per visit of Run), the continuous-time form and,
optionally, a Monte Carlo estimate side by side; the preemptive one adds its reactive
baseline from the same inputs and the time saved. `observed_summary` does the same from
observed outcome counts and mean times (`decision.Observations`). The `preempt makespan`
command prints them (`preempt.stages.makespan`).
"""

from __future__ import annotations

from typing import Any

from preempt.columns import OUTCOMES
from preempt.makespan import formulas, simulate
from preempt.makespan.decision import Observations
from preempt.makespan.params import PreemptiveParams, ReactiveParams
from preempt.makespan.regime import regime_of


def reactive_summary(
    p: ReactiveParams,
    simulate_n: int = 0,
    seed: int = 0,
    step_s: float = formulas.PAPER_STEP_S,
) -> dict[str, Any]:
    """printed_s / derived_s / continuous_s (+ Monte Carlo) for reactive inputs."""
    out: dict[str, Any] = {
        "inputs": {"p_success": p.p_success, "mts_s": p.mts_s, "mtf_s": p.mtf_s},
        "printed_s": formulas.eq9_printed_for(p),
        "derived_s": formulas.reactive_makespan(p, step_s),
        "continuous_s": formulas.reactive_makespan(p, 0.0),
        "step_s": step_s,
        "expected_attempts": 1.0 / p.p_success,
    }
    if simulate_n:
        mc = simulate.simulate_reactive(p, simulate_n, seed=seed)
        out["monte_carlo_s"], out["monte_carlo_se_s"] = mc.mean_s, mc.se_s
    return out


def preemptive_summary(
    p: PreemptiveParams,
    simulate_n: int = 0,
    seed: int = 0,
    step_s: float = formulas.PAPER_STEP_S,
) -> dict[str, Any]:
    """The preemptive makespan in every form, its reactive baseline, and the saving."""
    out: dict[str, Any] = {
        "inputs": p.as_dict(),
        "regime": regime_of(p.mts_s, p.mtf_s, p.mtn_s).value,
        "printed_s": formulas.eq1_printed_for(p),
        "derived_s": formulas.preemptive_makespan(p, step_s),
        "continuous_s": formulas.preemptive_makespan(p, 0.0),
        "step_s": step_s,
        "expected_attempts": formulas.expected_attempts_preemptive(p),
    }
    if simulate_n:
        mc = simulate.simulate_preemptive(p, simulate_n, seed=seed)
        out["monte_carlo_s"], out["monte_carlo_se_s"] = mc.mean_s, mc.se_s
    base = reactive_summary(p.reactive(), simulate_n, seed + 1, step_s)
    out["reactive_baseline"] = base
    out["saved_s"] = base["derived_s"] - out["derived_s"]
    out["saved_continuous_s"] = base["continuous_s"] - out["continuous_s"]
    out["saved_pct"] = 100.0 * out["saved_s"] / base["derived_s"]
    out["preemption_saves_time"] = out["saved_s"] > 0
    return out


def observed_summary(
    obs: Observations,
    simulate_n: int = 0,
    seed: int = 0,
    step_s: float = formulas.PAPER_STEP_S,
) -> dict[str, Any]:
    """`preemptive_summary` at the observed frequencies and mean times (+ the count)."""
    counts = obs.count_vector()
    total = counts.sum()
    probs = {f"p_{o}": float(c / total) for o, c in zip(OUTCOMES, counts, strict=True)}
    p = PreemptiveParams(**probs, mts_s=obs.mts.mean_s, mtf_s=obs.mtf.mean_s, mtn_s=obs.mtn.mean_s)
    out = preemptive_summary(p, simulate_n, seed, step_s)
    out["attempts_observed"] = int(total)
    return out
