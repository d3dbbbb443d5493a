"""Results rows and section of stage `makespan`: Eq. 9 and Eq. 1 against their chains.

Reads the stage's numbers (`metrics["makespan"]`, the parsed `metrics/makespan.json`:
`preempt.analysis.makespan_model.evaluate`): the rows set Eq. 9's prediction beside the
measured reactive makespan and Eq. 1 as printed beside its chain; the section gives the
derivation (`derived_forms`, rendered by `preempt.makespan.derive.as_text`), what the
discrepancies mean and worked numbers at the operating point. No params are read.
"""

from __future__ import annotations

from typing import Any

from preempt.makespan.derive import as_text
from preempt.paper import printed
from preempt.report.rows import Fragment, Row, Section

#: the metrics key this section reads (the report stage's `--input KEY=PATH`)
KEY = "makespan"

PLACEHOLDER_NOTE = (
    "predictor rates are ASSUMED placeholders (conf/makespan/paper.yaml "
    "predictor_placeholder), to be replaced by the detect stage; only MTN = "
    f"{printed('mtn_s'):.2f} s is printed in the paper"
)
#: where the section's claims about the printed p_S and p_F are argued
SWAP_DECISION = "../docs/decisions/0021-paper-swaps-p-s-and-p-f.md"


def _pct(a: float, b: float) -> float:
    return 100.0 * (a - b) / b


def _validity(numbers: dict[str, Any]) -> str:
    """Whether the paper's validity conditions hold at the point, and what failing costs."""
    p, op = numbers["preemptive"], numbers["operating_point"]
    regime = p["regime"]
    if regime == "valid":
        return "Both validity conditions hold at this point, so Eq. 1's chain applies."
    failed = []
    if op["mtn_s"] >= op["mts_s"]:
        failed.append(f"MTN ({op['mtn_s']:.2f} s) ≥ MTS ({op['mts_s']:.2f} s)")
    if op["mtn_s"] >= op["mtf_s"]:
        failed.append(f"MTN ({op['mtn_s']:.2f} s) ≥ MTF ({op['mtf_s']:.2f} s)")
    return (
        f"**The paper's own validity condition fails here:** {' and '.join(failed)}. "
        f"By the paper's rule the chain changes (regime `{regime}`): derived "
        f"{p['derived_s']:.2f} s instead of {p['eq1_chain_s']:.2f} s from Eq. 1's chain."
    )


def _derivation(numbers: dict[str, Any]) -> list[str]:
    """The derived forms as a code block, and what Eq. 9's and Eq. 1's discrepancies are."""
    forms = numbers["derived_forms"]
    return [
        "Derived by `preempt makespan derive` from the chains of Fig. 3A/3B as data "
        "(`preempt.makespan.chains`): t = N·1 with N = (I − Q)⁻¹ of the paper's "
        "discrete-time chain (self-loop 1 − h/MTX per state, one step h per visit of Run).",
        "",
        "```",
        *(as_text(name, forms[name]) for name in ("Eq. 9 (reactive)", "Eq. 1 (preemptive)")),
        "```",
        "",
        "**Eq. 9 agrees** with its chain wherever P_S + P_F = 1. (The paper prints "
        "p_F = 0.498, p_S = 0.502; the data give the two swapped, see "
        f"[decision 0021]({SWAP_DECISION}).)",
        "",
        "**Eq. 1 disagrees** with its own chain: with joint per-attempt P_X summing to 1, "
        "an attempt returns to Run with probability P_FN + P_TN + P_FP + P_NCF, so the "
        "denominator is 1 − P_FN − P_FP − P_TN − P_NCF = P_TP + P_NCS. The printed "
        "denominator omits P_NCF, so Eq. 1 as printed equals the derived form times "
        "(P_TP + P_NCS) / (P_TP + P_NCS + P_NCF): it underestimates whenever "
        "non-classified failures occur. The numerator (MTN for both TN and FN, which "
        "restart after MTN) is consistent with the chain. We use the derived form; the "
        "printed one stays available as `preempt.makespan.formulas.eq1_printed`.",
    ]


def _worked_example(numbers: dict[str, Any]) -> str:
    """Eq. 1's forms at the operating point, beside the measured preemptive makespan."""
    p, op = numbers["preemptive"], numbers["operating_point"]
    j = op["joint"]
    ps_eff = j["tp"] + j["ncs"]
    placeholder = " (placeholder predictor)" if op["predictor_is_placeholder"] else ""
    assumed = " (the placeholder's: this detector never said Neg)" if op["mtn_assumed"] else ""
    return (
        f"Worked example at the operating point{placeholder}: P_TP = {j['tp']:.4f}, "
        f"P_FN = {j['fn']:.4f}, P_TN = {j['tn']:.4f}, P_FP = {j['fp']:.4f}, "
        f"P_NCS = {j['ncs']:.4f}, P_NCF = {j['ncf']:.4f}, MTS = {op['mts_s']:.2f} s, "
        f"MTF = {op['mtf_s']:.2f} s, MTN = {op['mtn_s']:.2f} s{assumed}: Eq. 1 as printed "
        f"{p['printed_s']:.2f} s, Eq. 1's chain derived {p['eq1_chain_s']:.2f} s (ratio "
        f"{p['printed_s'] / p['eq1_chain_s']:.4f} = {ps_eff:.4f} / "
        f"{ps_eff + j['ncf']:.4f}). {_validity(numbers)} With the validity conditions "
        f"applied: derived {p['derived_s']:.2f} s, continuous {p['continuous_s']:.2f} s, "
        f"Monte Carlo {p['monte_carlo_s']:.2f} ± {p['monte_carlo_se_s']:.2f} s; measured "
        f"preemptive makespan {p['measured_s']:.2f} s."
    )


def _time_models(numbers: dict[str, Any]) -> list[str]:
    """Discrete against continuous time, the reactive identity, the validity rule."""
    r, p = numbers["reactive"], numbers["preemptive"]
    return [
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


def section_markdown(numbers: dict[str, Any]) -> str:
    """The derivation, the discrepancies, and worked numeric examples."""
    lines = [*_derivation(numbers), "", _worked_example(numbers), "", *_time_models(numbers)]
    return "\n".join(lines)


def _rows(numbers: dict[str, Any]) -> list[Row]:
    r, p = numbers["reactive"], numbers["preemptive"]
    err = _pct(r["derived_s"], r["measured_s"])
    err_c = _pct(r["continuous_s"], r["measured_s"])
    placeholder = numbers["operating_point"]["predictor_is_placeholder"]
    return [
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


def fragment(metrics: dict[str, Any], params: dict[str, Any]) -> Fragment:
    """The three rows and the derivation section, from `metrics["makespan"]`."""
    numbers = metrics[KEY]
    section = Section(
        "Makespan model: Eq. 9 and Eq. 1 against their chains", section_markdown(numbers)
    )
    return Fragment(rows=_rows(numbers), sections=[section])
