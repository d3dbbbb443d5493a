"""The makespan model at the experiment: Eq. 9 and Eq. 1 against their chains and the data.

At the experiment's operating point (reactive p_success, MTS, MTF from the experiment
statistics; the predictor's conditional rates and MTN from stage `detect`, or the ASSUMED
`makespan.predictor_placeholder`), every form of both makespans (printed, derived discrete
time, continuous time, Monte Carlo) beside the measured ones; the symbolic forms of
`preempt.makespan.derive`; and the Fig. 6 sweep around the point with its break-even
values. Numbers only: `preempt.report.makespan` writes the sentences, stage `makespan`
(`preempt.stages.makespan`) the files.
"""

from __future__ import annotations

import logging
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import pandas as pd

from preempt.makespan import derive, formulas, simulate
from preempt.makespan.chains import regime_of
from preempt.makespan.params import MakespanInputError, PreemptiveParams, ReactiveParams
from preempt.makespan.sweep import SWEEP_PARAMETERS, break_even, operating_point_from, sweep

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class ModelInputs:
    """The parsed experiment statistics and the predictor's operating point."""

    stats: Mapping[str, Any]
    predictor: Mapping[str, Any]
    predictor_is_placeholder: bool


def model_inputs(
    stats: Mapping[str, Any],
    operating_point: Mapping[str, Any] | None,
    cfg: Mapping[str, Any],
    source: str,
) -> ModelInputs:
    """The inputs; `operating_point` None takes the placeholder predictor of `cfg`.

    `source` names the operating point's file in messages.
    """
    if operating_point is None:
        return ModelInputs(stats, dict(cfg["predictor_placeholder"]), True)
    predictor = dict(operating_point)
    if "mtn_s" in predictor and predictor["mtn_s"] is None:
        predictor = _without_neg(predictor, cfg, source)
    return ModelInputs(stats, predictor, False)


def _without_neg(predictor: dict[str, Any], cfg: Mapping[str, Any], source: str) -> dict[str, Any]:
    """A detector that never said Neg has no MTN; Eq. 1 does not depend on it then.

    The worked example and the sweep still need a time for a Neg (the sweep varies the
    Neg rates), so the placeholder's MTN stands in, logged and marked `mtn_assumed`.
    """
    negs = [predictor.get(k) for k in ("neg_given_success", "neg_given_failure")]
    if any(v is None or float(v) > 0 for v in negs):
        raise MakespanInputError(f"{source}: mtn_s is null although the detector said Neg")
    mtn = float(cfg["predictor_placeholder"]["mtn_s"])
    log.warning(
        "%s: the detector never said Neg; MTN undefined, the placeholder's %.2f s stands in "
        "(Eq. 1 does not depend on it)",
        source,
        mtn,
    )
    return {**predictor, "mtn_s": mtn, "mtn_assumed": True}


def _measured(stats: Mapping[str, Any], experiment: str, source: str) -> float:
    try:
        value = float(stats[experiment]["makespan_mean_s"])
    except (KeyError, TypeError, ValueError) as err:
        raise MakespanInputError(
            f"{source}: {experiment}.makespan_mean_s missing or not a number"
        ) from err
    return value


def _reactive(r: ReactiveParams, measured_s: float, cfg: Mapping[str, Any]) -> dict[str, Any]:
    step = float(cfg["step_s"])
    mc = simulate.simulate_reactive(r, int(cfg["simulate_episodes"]), seed=int(cfg["seed"]))
    return {
        "printed_s": formulas.eq9_printed_for(r),
        "derived_s": formulas.reactive_makespan(r, step),
        "continuous_s": formulas.reactive_makespan(r, 0.0),
        "monte_carlo_s": mc.mean_s,
        "monte_carlo_se_s": mc.se_s,
        "measured_s": measured_s,
        "expected_attempts": 1.0 / r.p_success,
    }


def _preemptive(p: PreemptiveParams, measured_s: float, cfg: Mapping[str, Any]) -> dict[str, Any]:
    step, validity = float(cfg["step_s"]), bool(cfg["apply_validity"])
    episodes, seed = int(cfg["simulate_episodes"]), int(cfg["seed"])
    mc = simulate.simulate_preemptive(p, episodes, seed=seed + 1, apply_validity=validity)
    return {
        "printed_s": formulas.eq1_printed_for(p),
        "eq1_chain_s": formulas.preemptive_makespan(p, step, apply_validity=False),
        "derived_s": formulas.preemptive_makespan(p, step, validity),
        "continuous_s": formulas.preemptive_makespan(p, 0.0, validity),
        "monte_carlo_s": mc.mean_s,
        "monte_carlo_se_s": mc.se_s,
        "measured_s": measured_s,
        "expected_attempts": formulas.expected_attempts_preemptive(p),
        "regime": regime_of(p.mts_s, p.mtf_s, p.mtn_s).value,
        "validity_conditions_applied": validity,
    }


def compute(inputs: ModelInputs, cfg: Mapping[str, Any], stats_source: str) -> dict[str, Any]:
    """Both makespans in every form at the operating point, as a JSON-ready dict.

    `cfg` is params `makespan`; `stats_source` names the statistics' file in messages.
    """
    op = operating_point_from(inputs.stats, inputs.predictor, stats_source)
    r, p = op.reactive(), op.preemptive()
    measured_r = _measured(inputs.stats, "reactive", stats_source)
    measured_p = _measured(inputs.stats, "preemptive", stats_source)
    reactive, preemptive = _reactive(r, measured_r, cfg), _preemptive(p, measured_p, cfg)
    return {
        "step_s": float(cfg["step_s"]),
        "operating_point": {
            "p_success": op.p_success,
            "mts_s": op.mts_s,
            "mtf_s": op.mtf_s,
            "mtn_s": op.mtn_s,
            "mtn_assumed": bool(inputs.predictor.get("mtn_assumed", False)),
            "joint": p.probs,
            "predictor_is_placeholder": inputs.predictor_is_placeholder,
        },
        "reactive": reactive,
        "preemptive": preemptive,
        "saved_s": reactive["derived_s"] - preemptive["derived_s"],
    }


def sweep_table(inputs: ModelInputs, cfg: Mapping[str, Any], stats_source: str) -> pd.DataFrame:
    """The Fig. 6 table around the operating point (params `makespan.sweep`)."""
    parameters = tuple(cfg["sweep"]["parameters"])
    unknown = [name for name in parameters if name not in SWEEP_PARAMETERS]
    if not parameters or unknown:
        raise MakespanInputError(
            f"params makespan.sweep.parameters = {list(parameters)}: name one or more of "
            f"{list(SWEEP_PARAMETERS)}"
        )
    op = operating_point_from(inputs.stats, inputs.predictor, stats_source)
    table = sweep(
        op,
        parameters=parameters,
        points=int(cfg["sweep"]["points"]),
        time_factor=float(cfg["sweep"]["time_factor"]),
        step_s=float(cfg["step_s"]),
        apply_validity=bool(cfg["apply_validity"]),
    )
    table["predictor_is_placeholder"] = inputs.predictor_is_placeholder
    return table


def evaluate(
    inputs: ModelInputs, cfg: Mapping[str, Any], stats_source: str
) -> tuple[dict[str, Any], pd.DataFrame]:
    """(every number of `metrics/makespan.json`, the sweep table)."""
    numbers = compute(inputs, cfg, stats_source)
    table = sweep_table(inputs, cfg, stats_source)
    numbers["break_even"] = break_even(table)
    numbers["derived_forms"] = derive.forms()
    return numbers, table
