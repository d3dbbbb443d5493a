"""Stage `makespan`: derive the closed forms, check Eq. 9 and Eq. 1, sweep for Fig. 6.

Inputs: `metrics/experiment_stats.json` (reactive p_success, MTS, MTF and the measured
makespans), the `makespan` parameters, and optionally an operating-point JSON for the
predictor (the later `detect` stage); until then the predictor comes from
`makespan.predictor_placeholder`, an assumption the outputs say is one.
Outputs: the results fragment (rows + the derivation as a Markdown section), a metrics
JSON with every number, and the tidy sweep table.
"""

from __future__ import annotations

import json
import logging
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import sympy as sp

from preempt import io
from preempt.makespan import derive, formulas, simulate
from preempt.makespan.chains import regime_of
from preempt.makespan.params import MakespanInputError
from preempt.makespan.sweep import (
    SWEEP_PARAMETERS,
    OperatingPoint,
    break_even,
    operating_point_from,
    sweep,
)
from preempt.results import Fragment, Row, Section

log = logging.getLogger(__name__)

PLACEHOLDER_NOTE = (
    "predictor rates are ASSUMED placeholders (conf/makespan/paper.yaml "
    "predictor_placeholder), to be replaced by the detect stage; only MTN = 36.26 s is "
    "printed in the paper"
)


@dataclass(frozen=True)
class StageInputs:
    stats: dict[str, Any]
    predictor: dict[str, Any]
    predictor_is_placeholder: bool
    cfg: dict[str, Any]


def read_json(path: Path, what: str) -> dict[str, Any]:
    """A JSON object from `path`, with errors that name the file."""
    try:
        raw = json.loads(Path(path).read_text())
    except OSError as err:
        raise MakespanInputError(f"{path}: cannot read {what}: {err}") from err
    except json.JSONDecodeError as err:
        raise MakespanInputError(
            f"{path}: line {err.lineno}: not valid JSON ({err.msg}); regenerate {what}"
        ) from err
    if not isinstance(raw, dict):
        raise MakespanInputError(f"{path}: {what} must be a JSON object")
    return raw


def _measured(stats: dict[str, Any], experiment: str, source: str) -> float:
    try:
        value = float(stats[experiment]["makespan_mean_s"])
    except (KeyError, TypeError, ValueError) as err:
        raise MakespanInputError(
            f"{source}: {experiment}.makespan_mean_s missing or not a number"
        ) from err
    return value


def compute(inputs: StageInputs, stats_source: str = "experiment_stats") -> dict[str, Any]:
    """Every number of the stage, as a JSON-ready dict."""
    step = float(inputs.cfg.get("step_s", formulas.PAPER_STEP_S))
    validity = bool(inputs.cfg.get("apply_validity", True))
    op = operating_point_from(inputs.stats, inputs.predictor, stats_source)
    r, p = op.reactive(), op.preemptive()
    measured_r = _measured(inputs.stats, "reactive", stats_source)
    measured_p = _measured(inputs.stats, "preemptive", stats_source)
    episodes = int(inputs.cfg.get("simulate_episodes", 200_000))
    seed = int(inputs.cfg.get("seed", 0))
    mc_r = simulate.simulate_reactive(r, episodes, seed=seed)
    mc_p = simulate.simulate_preemptive(p, episodes, seed=seed + 1, apply_validity=validity)
    reactive = {
        "printed_s": formulas.eq9_printed_for(r),
        "derived_s": formulas.reactive_makespan(r, step),
        "continuous_s": formulas.reactive_makespan(r, 0.0),
        "monte_carlo_s": mc_r.mean_s,
        "monte_carlo_se_s": mc_r.se_s,
        "measured_s": measured_r,
        "expected_attempts": 1.0 / r.p_success,
    }
    preemptive = {
        "printed_s": formulas.eq1_printed_for(p),
        "eq1_chain_s": formulas.preemptive_makespan(p, step, apply_validity=False),
        "derived_s": formulas.preemptive_makespan(p, step, validity),
        "continuous_s": formulas.preemptive_makespan(p, 0.0, validity),
        "monte_carlo_s": mc_p.mean_s,
        "monte_carlo_se_s": mc_p.se_s,
        "measured_s": measured_p,
        "expected_attempts": formulas.expected_attempts_preemptive(p),
        "regime": regime_of(p.mts_s, p.mtf_s, p.mtn_s).value,
        "validity_conditions_applied": validity,
    }
    return {
        "step_s": step,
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


def _pct(a: float, b: float) -> float:
    return 100.0 * (a - b) / b


def section_markdown(numbers: dict[str, Any]) -> str:
    """The derivation, the discrepancies, and worked numeric examples."""
    cmp_r, cmp_p = derive.compare_reactive(), derive.compare_preemptive()
    r, p, op = numbers["reactive"], numbers["preemptive"], numbers["operating_point"]
    j = op["joint"]
    ps_eff = j["tp"] + j["ncs"]
    placeholder = " (placeholder predictor)" if op["predictor_is_placeholder"] else ""
    assumed = " (the placeholder's: this detector never said Neg)" if op["mtn_assumed"] else ""
    regime = p["regime"]
    if regime == "valid":
        validity = "Both validity conditions hold at this point, so Eq. 1's chain applies."
    else:
        failed = []
        if op["mtn_s"] >= op["mts_s"]:
            failed.append(f"MTN ({op['mtn_s']:.2f} s) ≥ MTS ({op['mts_s']:.2f} s)")
        if op["mtn_s"] >= op["mtf_s"]:
            failed.append(f"MTN ({op['mtn_s']:.2f} s) ≥ MTF ({op['mtf_s']:.2f} s)")
        validity = (
            f"**The paper's own validity condition fails here:** {' and '.join(failed)}. "
            f"By the paper's rule the chain changes (regime `{regime}`): derived "
            f"{p['derived_s']:.2f} s instead of {p['eq1_chain_s']:.2f} s from Eq. 1's chain."
        )
    lines = [
        "Derived by `preempt makespan derive` from the chains of Fig. 3A/3B as data "
        "(`preempt.makespan.chains`): t = N·1 with N = (I − Q)⁻¹ of the paper's "
        "discrete-time chain (self-loop 1 − h/MTX per state, one step h per visit of Run).",
        "",
        "```",
        derive.as_text(cmp_r),
        derive.as_text(cmp_p),
        "```",
        "",
        "**Eq. 9 agrees** with its chain wherever P_S + P_F = 1. (The paper prints "
        "p_F = 0.498, p_S = 0.502; the data give the two swapped, see NOTES.md.)",
        "",
        "**Eq. 1 disagrees** with its own chain: with joint per-attempt P_X summing to 1, "
        "an attempt returns to Run with probability P_FN + P_TN + P_FP + P_NCF, so the "
        "denominator is 1 − P_FN − P_FP − P_TN − P_NCF = P_TP + P_NCS. The printed "
        "denominator omits P_NCF, so Eq. 1 as printed equals the derived form times "
        "(P_TP + P_NCS) / (P_TP + P_NCS + P_NCF): it underestimates whenever "
        "non-classified failures occur. The numerator (MTN for both TN and FN, which "
        "restart after MTN) is consistent with the chain. We use the derived form; the "
        "printed one stays available as `preempt.makespan.formulas.eq1_printed`.",
        "",
        f"Worked example at the operating point{placeholder}: P_TP = {j['tp']:.4f}, "
        f"P_FN = {j['fn']:.4f}, P_TN = {j['tn']:.4f}, P_FP = {j['fp']:.4f}, "
        f"P_NCS = {j['ncs']:.4f}, P_NCF = {j['ncf']:.4f}, MTS = {op['mts_s']:.2f} s, "
        f"MTF = {op['mtf_s']:.2f} s, MTN = {op['mtn_s']:.2f} s{assumed}: Eq. 1 as printed "
        f"{p['printed_s']:.2f} s, Eq. 1's chain derived {p['eq1_chain_s']:.2f} s (ratio "
        f"{p['printed_s'] / p['eq1_chain_s']:.4f} = {ps_eff:.4f} / "
        f"{ps_eff + j['ncf']:.4f}). {validity} With the validity conditions applied: "
        f"derived {p['derived_s']:.2f} s, continuous {p['continuous_s']:.2f} s, Monte Carlo "
        f"{p['monte_carlo_s']:.2f} ± {p['monte_carlo_se_s']:.2f} s; measured preemptive "
        f"makespan {p['measured_s']:.2f} s.",
        "",
        "**Discrete against continuous time.** Each visit of Run costs one step "
        f"h = {numbers['step_s']:g} s, so the discrete form exceeds the continuous one by "
        "h · E[attempts] = h / P(episode ends in an attempt): reactive "
        f"{r['derived_s'] - r['continuous_s']:.2f} s "
        f"({_pct(r['derived_s'], r['continuous_s']):.1f} %), preemptive "
        f"{p['derived_s'] - p['continuous_s']:.2f} s "
        f"({_pct(p['derived_s'], p['continuous_s']):.1f} %).",
        "",
        f"Reactive at the experiment: printed {r['printed_s']:.2f} s, derived "
        f"{r['derived_s']:.2f} s, continuous {r['continuous_s']:.2f} s, Monte Carlo "
        f"{r['monte_carlo_s']:.2f} ± {r['monte_carlo_se_s']:.2f} s; measured "
        f"{r['measured_s']:.2f} s. Note that the continuous form evaluated with p_S, MTS "
        "and MTF estimated from the same attempts is an identity: MTS + MTF · n_F / n_S "
        "is the total attempt time over the number of episodes, i.e. the measured mean "
        "makespan (up to gaps between attempts). Agreement with the measured reactive "
        "makespan therefore does not validate the model; only the 1 s step separates the "
        "discrete form from it.",
        "",
        "**Validity conditions** (MTN < MTF, MTN < MTS) select the chain: MTN ≥ MTF puts "
        "MTF in the TN term; MTN ≥ MTS makes FN end in Done after MTS (denominator "
        "P_TP + P_NCS + P_FN); both make the preemptive chain the reactive one. Caveat: "
        "if P_FN counts only attempts classified negative before they ended (as measured "
        "by running the classifier on reactive attempts), every FN would be aborted under "
        "preemption whatever the means; the rule compares means only. "
        "`makespan.apply_validity: false` evaluates Eq. 1's chain everywhere "
        f"(here {p['eq1_chain_s']:.2f} s).",
    ]
    return "\n".join(lines)


def fragment(numbers: dict[str, Any]) -> Fragment:
    """The results rows and the derivation section."""
    r, p = numbers["reactive"], numbers["preemptive"]
    err = _pct(r["derived_s"], r["measured_s"])
    err_c = _pct(r["continuous_s"], r["measured_s"])
    placeholder = numbers["operating_point"]["predictor_is_placeholder"]
    rows = [
        Row(
            id="eq9_reactive_predicted_s",
            quantity="Reactive makespan predicted by Eq. 9 (derived chain, discrete time)",
            paper=None,
            reproduced=r["derived_s"],
            unit="s",
            note=(
                f"printed Eq. 9 {r['printed_s']:.2f} s, derived {r['derived_s']:.2f} s, "
                f"continuous {r['continuous_s']:.2f} s, Monte Carlo {r['monte_carlo_s']:.2f} "
                f"± {r['monte_carlo_se_s']:.2f} s; measured {r['measured_s']:.2f} s "
                "(metrics/experiment_stats.json)"
            ),
        ),
        Row(
            id="eq9_error_pct",
            quantity="Error of Eq. 9 against the measured reactive makespan",
            paper=None,
            reproduced=err,
            unit="%",
            note=(
                f"paper claims 'not exceeding 3% error'; derived (discrete) {err:+.2f} %, "
                f"continuous {err_c:+.2f} %"
            ),
        ),
        Row(
            id="eq1_printed_vs_derived",
            quantity="Eq. 1 as printed minus the derived preemptive makespan",
            paper=None,
            reproduced=p["printed_s"] - p["eq1_chain_s"],
            unit="s",
            note=(
                "printed denominator omits P_NCF (derived: 1 − P_FN − P_FP − P_TN − P_NCF); "
                f"printed {p['printed_s']:.2f} s vs Eq. 1's chain {p['eq1_chain_s']:.2f} s; "
                f"regime at this point {p['regime']} (validity conditions applied: "
                f"{p['derived_s']:.2f} s)" + (f"; {PLACEHOLDER_NOTE}" if placeholder else "")
            ),
        ),
    ]
    section = Section(
        "Makespan model: Eq. 9 and Eq. 1 against their chains", section_markdown(numbers)
    )
    return Fragment(rows=rows, sections=[section])


def load_inputs(stats_path: Path, cfg: dict[str, Any], operating_point: Path | None) -> StageInputs:
    stats = read_json(stats_path, "experiment statistics (stage experiment_stats)")
    if operating_point is not None:
        predictor = read_json(operating_point, "the predictor's operating point")
        placeholder = False
        if predictor.get("mtn_s", 0.0) is None:
            predictor = _without_neg(predictor, cfg, operating_point)
    else:
        if "predictor_placeholder" not in cfg:
            raise MakespanInputError(
                "params: makespan.predictor_placeholder missing and no --operating-point given"
            )
        predictor = dict(cfg["predictor_placeholder"])
        placeholder = True
    return StageInputs(stats, predictor, placeholder, cfg)


def _without_neg(predictor: dict[str, Any], cfg: dict[str, Any], path: Path) -> dict[str, Any]:
    """A detector that never said Neg has no MTN; Eq. 1 does not depend on it then.

    The worked example and the sweep still need a time for a Neg (the sweep varies the
    Neg rates), so the placeholder's MTN stands in, logged and marked `mtn_assumed`.
    """
    negs = [predictor.get(k) for k in ("neg_given_success", "neg_given_failure")]
    if any(v is None or float(v) > 0 for v in negs):
        raise MakespanInputError(f"{path}: mtn_s is null although the detector said Neg")
    mtn = cfg.get("predictor_placeholder", {}).get("mtn_s")
    if mtn is None:
        raise MakespanInputError(
            f"{path}: the detector never said Neg (mtn_s null) and params "
            "makespan.predictor_placeholder.mtn_s is missing to stand in for it"
        )
    log.warning(
        "%s: the detector never said Neg; MTN undefined, the placeholder's %.2f s stands in "
        "(Eq. 1 does not depend on it)",
        path,
        float(mtn),
    )
    return {**predictor, "mtn_s": float(mtn), "mtn_assumed": True}


def run_stage(
    stats_path: Path,
    cfg: dict[str, Any],
    fragment_path: Path,
    metrics_path: Path,
    sweep_path: Path,
    operating_point: Path | None = None,
) -> dict[str, Any]:
    """Compute, write the three outputs atomically, and return the numbers."""
    inputs = load_inputs(stats_path, cfg, operating_point)
    numbers = compute(inputs, str(stats_path))
    sweep_cfg = cfg.get("sweep", {})
    op: OperatingPoint = operating_point_from(inputs.stats, inputs.predictor, str(stats_path))
    table = sweep(
        op,
        parameters=tuple(sweep_cfg.get("parameters") or SWEEP_PARAMETERS),
        points=int(sweep_cfg.get("points", 101)),
        time_factor=float(sweep_cfg.get("time_factor", 3.0)),
        step_s=numbers["step_s"],
        apply_validity=bool(cfg.get("apply_validity", True)),
    )
    table["predictor_is_placeholder"] = inputs.predictor_is_placeholder
    numbers["break_even"] = break_even(table)
    with io.atomic_path(sweep_path) as tmp:
        table.to_csv(tmp, index=False)
    numbers["derived_forms"] = {
        cmp.name: {
            "derived": sp.sstr(cmp.derived),
            "continuous": sp.sstr(cmp.continuous),
            "printed": None if cmp.printed is None else sp.sstr(cmp.printed),
            "agrees_with_printed": cmp.agrees,
        }
        for cmp in derive.derive_all()
    }
    io.write_json(metrics_path, numbers)
    fragment(numbers).write(fragment_path)
    return numbers
