"""Results rows and section of stage `detect`: our detector, Eq. 1 from it, the authors'.

Reads the stage's metrics (`metrics["detect"]`, the parsed `metrics/detect.json`): the
held-out confusion matrix and mean times, Eq. 1 from them against the measured
preemptive makespan, the counterfactual replay, the oracle bound and Eq. 1 with the
authors' reconstructed detector (`model_vs_experiment`, `bounds`), the authors'
detector's MTN and first-output lag, and the agreement of the two detectors. Without a
model the stage reconstructs only the authors' detector, and only its rows appear.
Paper values come from `preempt.paper` (None where the paper prints none).
"""

from __future__ import annotations

from typing import Any

from preempt.columns import OUTCOMES
from preempt.paper import printed
from preempt.report.rows import Fragment, Row, Section

#: the metrics key this section reads (the report stage's `--input KEY=PATH`)
KEY = "detect"


def _s(x: float | None) -> str:
    return "—" if x is None else f"{x:.4g}"


def _pct(x: float | None, ref: float | None) -> str:
    return "—" if x is None or not ref else f"{100.0 * (x - ref) / ref:+.2f} %"


def _ci(ci: list[float | None]) -> str:
    """A bootstrap interval of `preempt.analysis.bounds.interval`: None without finite draws."""
    return "—" if ci[0] is None else f"[{ci[0]:.1f}, {ci[1]:.1f}]"


def _replay_ci(ci: list[float | None]) -> str:
    """A replay's interval: its ends are replicates' means, finite or infinite (a replicate
    where no episode ends), and the metrics hold an infinite end as null."""
    lo, hi = (float("inf") if x is None else x for x in ci)
    return f"[{lo:.1f}, {hi:.1f}]"


def rule_text(m: dict[str, Any]) -> str:
    """The rule and the time convention in words (every row's note and the section)."""
    rule = m["rule"]
    return (
        f"P {rule['comparison']} {rule['threshold']}, {rule['window']}-sample windows from "
        f"{rule['start']} + {rule['start_offset_samples']}; times from the attempt's first "
        f"sample ({m['time_source']})"
    )


def _held_rows(m: dict[str, Any]) -> list[Row]:
    """The confusion counts, the mean times and Eq. 1 from our held-out matrix."""
    held = m["held_out"]
    where = f"our detector on {held['experiment']} ({held['attempts']} attempts); {rule_text(m)}"
    rows = [
        Row(
            f"confusion_{cell}",
            f"{cell.upper()} count (P_{cell.upper()} = {held['rates'][cell]:.3f})",
            None,
            held["counts"][cell],
            "count",
            where + "; Fig. 2D, where the paper shows it, has no image in the source",
        )
        for cell in OUTCOMES
    ]
    times = (
        ("mts_s", "MTS: mean duration of true successes", None),
        ("mtf_s", "MTF: mean duration of true failures", None),
        ("mtn_s", "MTN: mean time to a Neg decision (TN + FN)", printed("mtn_s")),
        ("mtp_s", "MTP: mean time to a Pos decision (TP + FP)", None),
    )
    rows += [Row(rid, quantity, paper, held[rid], "s", where) for rid, quantity, paper in times]
    eq1 = m["eq1"]
    rows.append(
        Row(
            "eq1_predicted_preemptive_s",
            "Eq. 1 (derived, unit step) preemptive makespan from our confusion matrix",
            None,
            eq1["derived_step1_s"],
            "s",
            f"Eq. 1's chain, FN and TN cut at their decision; continuous time "
            f"{_s(eq1['derived_step0_s'])} s; as printed {_s(eq1['eq1_printed_s'])} s; "
            f"with the paper's validity rule {_s(eq1['derived_validity_rule_s'])} s",
        )
    )
    rows.append(
        Row(
            "eq1_error_pct",
            "Eq. 1 prediction against the measured preemptive makespan",
            None,
            eq1["error_pct"],
            "%",
            f"derived form against the measured {_s(eq1['measured_preemptive_s'])} s "
            f"(experiment_stats); printed form {_s(eq1['printed_error_pct'])} %; "
            "the paper says its error does not exceed 3 %",
        )
    )
    return rows


def _replay_row(mve: dict[str, Any], ci_how: str) -> Row:
    """Row replay_makespan_mean_s: the reactive episodes under our detector."""
    rep = mve["replay"]
    st, rs = rep["structure"], rep["resampled"]
    eq1 = mve["eq1_ours"]
    return Row(
        "replay_makespan_mean_s",
        "Counterfactual replay: reactive episodes under our detector, cut at the first Neg",
        None,
        st["expected_s"],
        "s",
        f"structure-preserving replay (real episodes; after a cut success, attempts drawn "
        f"from the pool), exact mean; {ci_how} {_replay_ci(st['ci_s'])}, Monte Carlo mean "
        f"{_s(st['mc_mean_s'])}, SD {_s(st['mc_sd_s'])} s; fully resampled "
        f"{_s(rs['mc_mean_s'])} s {_replay_ci(rs['ci_s'])} (same exact mean); vs Eq. 1 "
        f"continuous {_s(eq1['derived_step0_s']['value'])} s, unit step "
        f"{_s(eq1['derived_step1_s']['value'])} s (replay + 1 s per attempt: "
        f"{_s(rep['expected_step1_s'])} s); measured preemptive (authors' detector) "
        f"{_s(mve['measured'].get('preemptive_s'))} s",
    )


def _oracle_row(mve: dict[str, Any], bounds: dict[str, Any], ci_how: str) -> Row:
    """Row oracle_makespan_s: failures stopped at their first window's end."""
    oracle = mve["oracle"]
    return Row(
        "oracle_makespan_s",
        "Oracle bound: failures stopped at their first window's end, successes complete",
        None,
        oracle["value"],
        "s",
        f"reactive attempts, continuous time; {ci_how.split(' (')[0]} {_ci(oracle['ci_s'])}; "
        f"unit step {_s(oracle['step1_s'])} s; reactive bound {_s(bounds['reactive_s'])} s, "
        f"ours at the paper's rule {_s(bounds['ours_paper_rule_s'])} s, authors' measured "
        f"{_s(bounds['authors_measured_s'])} s",
    )


def _authors_eq1_row(mve: dict[str, Any]) -> Row:
    """Row eq1_authors_detector_s: Eq. 1 with the authors' reconstructed statistics."""
    measured = mve["measured"].get("preemptive_s")
    authors = mve["eq1_authors"]
    transfer = authors["with_reactive_mts_mtf"]
    return Row(
        "eq1_authors_detector_s",
        "Eq. 1 (derived, unit step) with the authors' detector's reconstructed statistics",
        None,
        authors["derived_step1_s"],
        "s",
        f"preemptive experiment: P_TN + P_FN = {authors['rates']['neg']:.3f} (Neg; TN and FN "
        f"indistinguishable, Eq. 1 needs only the sum), MTN {_s(authors['mtn_s'])} s, MTS "
        f"{_s(authors['mts_s'])} s (successes), MTF {_s(authors['mtf_s'])} s (FP + NCF, not "
        f"preempted); {_pct(authors['derived_step1_s'], measured)} vs measured "
        f"{_s(measured)} s; continuous {_s(authors['derived_step0_s'])} s "
        f"({_pct(authors['derived_step0_s'], measured)}: an identity up to the samples after "
        f"each Neg), printed {_s(authors['printed_s'])} s "
        f"({_pct(authors['printed_s'], measured)}); with the reactive MTS / MTF "
        f"{_s(transfer.get('derived_step1_s', {}).get('value'))} s",
    )


def _versus_rows(mve: dict[str, Any], bounds: dict[str, Any]) -> list[Row]:
    """Rows replay_makespan_mean_s, oracle_makespan_s, eq1_authors_detector_s."""
    boot = mve["bootstrap"]
    ci_how = (
        f"{100 * boot['confidence']:.0f} % bootstrap CI over resampled episodes "
        f"({boot['replicates']} replicates x {boot['episodes_per_replicate']} episodes)"
    )
    return [_replay_row(mve, ci_how), _oracle_row(mve, bounds, ci_how), _authors_eq1_row(mve)]


def _authors_rows(m: dict[str, Any]) -> list[Row]:
    """The authors' recorded detector: its MTN and the lag of its first output."""
    authors = m["authors_detector"]
    rows = [
        Row(
            "authors_detector_mtn_s",
            "MTN of the authors' recorded detector (reconstructed)",
            None,
            authors["mtn_s"],
            "s",
            f"{authors['experiment']}: {authors['preempted']} of {authors['attempts']} attempts "
            f"preempted, {authors['non_classified']} non-classified; paper's MTN "
            f"{printed('mtn_s')} s is compared in row mtn_s",
        )
    ]
    if authors.get("first_output_after_contact_s") is not None:
        rows.append(
            Row(
                "authors_first_output_after_contact_s",
                "the authors' detector: first live output after first contact (median)",
                printed("prediction_start_s"),
                authors["first_output_after_contact_s"],
                "s",
                f"{authors['experiment']}: median "
                f"{authors['first_output_after_contact_samples']:.0f} samples from our contact "
                "index to the recorded detector's first output, over "
                f"{authors['attempts_with_output_and_contact']} attempts with both; the text "
                "says 7.0 s (one 350-sample window), the caption of Fig. 5 7.5 s",
            )
        )
    return rows


def _agreement_row(m: dict[str, Any]) -> Row:
    """Row detector_agreement_pct: our decisions against the authors' recorded ones."""
    agree = m["agreement"]["aligned_to_recorded_start"]
    return Row(
        "detector_agreement_pct",
        "our decisions equal to the authors' recorded ones (Pos / Neg / none)",
        None,
        agree["agreement_pct"],
        "%",
        f"{m['agreement']['experiment']}, our first window aligned to the robot's "
        f"first output; with the rule's start: "
        f"{_s(m['agreement']['rule_start']['agreement_pct'])} %; mean decision "
        f"time difference where both decided alike: {_s(agree['time_diff_mean_s'])} s",
    )


def _section(m: dict[str, Any]) -> Section:
    authors = m["authors_detector"]
    return Section(
        "Early failure detection (stage detect)",
        "Rule: " + rule_text(m) + ". The authors' recorded detector, reconstructed with the "
        f"same rule on {authors['experiment']}: MTN {_s(authors['mtn_s'])} s, preempted "
        f"{_s(authors['preempted_fraction'])}, non-classified "
        f"{_s(authors['non_classified_fraction'])} of attempts; its first output follows "
        f"our contact index by {_s(authors.get('first_output_after_contact_samples'))} samples "
        "(median), not the 350 of the paper's text.",
    )


def fragment(metrics: dict[str, Any], params: dict[str, Any]) -> Fragment:
    """The stage's rows and section (`params` is not read: the metrics record the rule)."""
    m = metrics[KEY]
    ours = "held_out" in m  # the stage ran our detector (it had a model)
    rows = _held_rows(m) if ours else []
    if "model_vs_experiment" in m:
        rows += _versus_rows(m["model_vs_experiment"], m["bounds"])
    rows += _authors_rows(m)
    if ours:
        rows.append(_agreement_row(m))
    return Fragment(rows=rows, sections=[_section(m)])
