"""Results rows and section of stage `zoo`: the best detector and the makespan-optimal rule.

Reads the stage's metrics (`metrics["zoo"]`, the parsed `metrics/zoo.json`): the best
(model, rule) by training score, the protocol's sizes, the measured preemptive makespan
it is compared with and every model's entry, tabulated by `preempt.analysis.zoo_table`
(the rows of metrics/zoo.csv). Rows best_detector, best_eq1_predicted_preemptive_s,
optimised_threshold, eq1_optimised_preemptive_s, and (issue 17) the stopping policy's and
the best row's verification makespans with their episode-bootstrap intervals and the
paired difference against the paper's rule; a per-model section; per recording day
(`preempt.report.zoo_days`).
"""

from __future__ import annotations

from typing import Any

from preempt.analysis.zoo_table import table_rows
from preempt.paper import printed
from preempt.report import zoo_days
from preempt.report.rows import Fragment, Row, Section

#: the metrics key this section reads (the report stage's `--input KEY=PATH`)
KEY = "zoo"


def _s(x: float | None, fmt: str = ".1f") -> str:
    return "—" if x is None else format(x, fmt)


def _rule_text(r: dict[str, Any]) -> str:
    if r["threshold"] is None:  # a fitted policy, not one threshold
        return f"policy {r['rule']}"
    return f"θ {r['threshold']:.4g}, start +{r['start_offset_samples']} samples"


def _ci(lo: float | None, hi: float | None) -> str:
    return f"[{_s(lo)}, {_s(hi)}]"


def _protocol(summary: dict[str, Any]) -> str:
    sel = summary["selection"]
    if sel.get("chosen_on") == "out_of_fold":
        return (
            "chosen on the training experiment only (the out-of-fold traces of "
            f"{sel['out_of_fold_attempts']} training attempts from the cross-fit, "
            f"{sel['folds']}-fold CV of Eq. 1 derived, unit step; among the cross-fitted "
            "detectors, the fold ensemble @ensemble and the refit @refit)"
        )
    return (
        f"chosen on the training experiment only ({sel['validation_attempts']} held-out "
        f"validation attempts, {sel['folds']}-fold CV of Eq. 1 derived, unit step)"
    )


def _best_rows(summary: dict[str, Any]) -> list[Row]:
    """Rows best_detector and best_eq1_predicted_preemptive_s (none without a best)."""
    best = summary["best"]
    if best is None:
        return []
    rule = {"paper": "the paper's rule", "cv": "CV-selected rule"}.get(best["rule"], "policy")
    oof = summary["selection"].get("chosen_on") == "out_of_fold"
    score = (
        f"{'out-of-fold' if oof else 'validation'} makespan (fixed rule, nothing chosen)"
        if best["rule"] == "paper"
        else "CV estimate (pooled out-of-fold decisions)"
    )
    return [
        Row(
            "best_detector",
            "best detector of the zoo: its predicted makespan on training (the choice's score)",
            None,
            best["training_score_s"],
            "s",
            f"{best['model']} with {rule} ({_rule_text(best)}, decision every "
            f"{best['decision_period']} step(s)); score = {score}; {_protocol(summary)}"
            + _guard_text(summary.get("choice")),
        ),
        Row(
            "best_eq1_predicted_preemptive_s",
            "Eq. 1 (derived, unit step) makespan of the best detector, reactive verification",
            printed("preemptive_makespan_mean_s"),
            best["verification_eq1_s"],
            "s",
            f"{best['model']}, {_rule_text(best)}; paper column: the authors' detector, "
            "measured in the preemptive experiment (experiment_stats: "
            f"{_s(summary['measured_preemptive_s'], '.2f')} s); lower is better",
        ),
    ]


def _guard_text(choice: dict[str, Any] | None) -> str:
    """How the choice's guard went (empty for metrics without one)."""
    if not choice or choice.get("training_vs_reference") is None:
        return ""
    cand, ref = choice["candidate"], choice["reference"]
    diff = choice["training_vs_reference"]["eq1"]
    verdict = "below 0: kept" if choice["kept"] else "not below 0, so the reference is kept"
    return (
        f"; lowest training score {cand['model']} {cand['rule']} ({_s(cand['score_s'])} s), "
        f"paired training difference against {ref['model']}'s paper rule "
        f"{_s(diff['value_s'])} s {_ci(*diff['ci_s'])}: {verdict}"
    )


def _optimised_rows(summary: dict[str, Any], rows: list[dict[str, Any]]) -> list[Row]:
    """Rows optimised_threshold and eq1_optimised_preemptive_s: the reference model
    with its CV-selected rule (none where the zoo did not run it)."""
    fcn = summary["reference"]
    fcn_cv = next((r for r in rows if r["model"] == fcn and r["rule"] == "cv"), None)
    if fcn_cv is None:
        return []
    return [
        Row(
            "optimised_threshold",
            f"{fcn}'s makespan-optimal threshold (CV on training)",
            None,
            fcn_cv["threshold"],
            "probability",
            f"start +{fcn_cv['start_offset_samples']} samples after contact; "
            f"{_protocol(summary)}; the paper's rule is 0.90 from the first window",
        ),
        Row(
            "eq1_optimised_preemptive_s",
            f"Eq. 1 (derived, unit step) makespan of {fcn} with its optimised rule, reactive "
            "verification",
            printed("preemptive_makespan_mean_s"),
            fcn_cv["verification_eq1_s"],
            "s",
            f"{_rule_text(fcn_cv)}; CV estimate on training {_s(fcn_cv['training_score_s'])} s;"
            " paper column: the authors' detector's measured preemptive makespan",
        ),
    ]


def _policy_rows(summary: dict[str, Any]) -> list[Row]:
    """Issue 17's rows: the stopping policy chosen on training, the best row's replay and
    its paired difference against the paper's rule (none in metrics without them)."""
    out: list[Row] = []
    stop = summary.get("stopping_best")
    if stop is not None:
        where = (
            f"{stop['model']}, {stop['rule']} (best stopping variant by training CV "
            f"{_s(stop['training_score_s'])} s); reactive verification"
        )
        out += [
            Row(
                "stopping_policy_eq1_s",
                "Eq. 1 (derived, unit step) makespan of the makespan-optimal stopping policy",
                None,
                stop["verification_eq1_s"],
                "s",
                f"{where}; 95 % episode-bootstrap interval "
                f"{_ci(stop['verification_eq1_ci_low_s'], stop['verification_eq1_ci_high_s'])}"
                f" s; vs the paper's rule {_s(stop['vs_paper_eq1_s'])} s "
                f"{_ci(stop['vs_paper_eq1_ci_low_s'], stop['vs_paper_eq1_ci_high_s'])}",
            ),
            Row(
                "stopping_policy_replay_s",
                "counterfactual replay makespan of the stopping policy",
                None,
                stop["verification_replay_s"],
                "s",
                f"{where}; continuous time (sum of attempt times); interval "
                + _ci(stop["verification_replay_ci_low_s"], stop["verification_replay_ci_high_s"])
                + " s",
            ),
        ]
    best, diff = summary["best"], summary.get("best_vs_paper_rule")
    if best is None or diff is None:
        return out
    ref = diff["reference"]
    what = f"{best['model']}, {_rule_text(best)} (chosen on training)"
    return [
        *out,
        Row(
            "best_replay_makespan_s",
            "counterfactual replay makespan of the best detector, reactive verification",
            printed("preemptive_makespan_mean_s"),
            best["verification_replay_s"],
            "s",
            f"{what}; continuous time; 95 % episode-bootstrap interval "
            f"{_ci(best['verification_replay_ci_low_s'], best['verification_replay_ci_high_s'])}"
            " s; paper column: the authors' measured preemptive makespan",
        ),
        Row(
            "best_replay_ci_high_s",
            "upper end of the best detector's replay interval (95 %, episodes)",
            None,
            best["verification_replay_ci_high_s"],
            "s",
            what,
        ),
        Row(
            "best_vs_paper_rule_diff_s",
            f"Eq. 1 makespan of the best detector minus {ref['model']} with the paper's rule "
            "(paired, same verification attempts)",
            None,
            diff["eq1"]["value_s"],
            "s",
            f"{what}; negative = faster; 95 % paired interval {_ci(*diff['eq1']['ci_s'])} s; "
            f"replay difference {_s(diff['replay']['value_s'])} s {_ci(*diff['replay']['ci_s'])}",
        ),
        Row(
            "best_vs_paper_rule_diff_ci_high_s",
            "upper end of that paired difference's interval (below 0: the gain is real)",
            None,
            diff["eq1"]["ci_s"][1],
            "s",
            f"{what} against {ref['model']} with the paper's rule",
        ),
    ]


def _verdict(diff: float, lo: float | None, hi: float | None) -> str:
    """`diff` in words: faster or slower, and whether its paired interval excludes 0."""
    way = "slower" if diff > 0 else "faster"
    if lo is None or hi is None:
        return f"{abs(diff):.1f} s {way}, no interval (undefined bootstrap replicates)"
    if lo > 0 or hi < 0:
        real = "the interval excludes 0"
    else:
        real = "the interval includes 0: not distinguishable"
    return f"{abs(diff):.1f} s {way} [{lo:.1f}, {hi:.1f}], {real}"


def _findings(summary: dict[str, Any], rows: list[dict[str, Any]]) -> list[str]:
    """What the table says about the policies, in sentences computed from it."""
    ends = ("vs_paper_eq1_ci_low_s", "vs_paper_eq1_ci_high_s")
    # rows without a finite interval (older metrics, undefined replicates) compare nothing
    against = [r for r in rows if r["rule"] != "paper" and None not in (r[k] for k in ends)]
    faster = [r for r in against if r["vs_paper_eq1_ci_high_s"] < 0]
    slower = [r for r in against if r["vs_paper_eq1_ci_low_s"] > 0]
    lines = []
    if against:  # metrics written before the intervals have none to compare
        named = ", ".join(f"{r['model']} {r['rule']}" for r in faster)
        lines.append(
            "Δ is each row's Eq. 1 minus the same model's paper rule on the same verification "
            f"episodes (paired bootstrap). Of the {len(against)} other (model, policy) rows, "
            f"{len(faster)} are faster than their model's paper rule with an interval below 0"
            + (f" ({named})" if faster else "")
            + f" and {len(slower)} slower with an interval above 0."
        )
    stop = summary.get("stopping_best")
    if stop is not None and stop["vs_paper_eq1_s"] is not None:
        verdict = _verdict(
            stop["vs_paper_eq1_s"], stop["vs_paper_eq1_ci_low_s"], stop["vs_paper_eq1_ci_high_s"]
        )
        cal = _policy(summary, stop["model"], stop["rule"]).get("policy", {}).get("calibrator")
        reads = (
            "It runs on the model's raw probabilities, while its optimality assumes calibrated "
            "ones conditioned on the attempt still running"
            if cal is None
            else f"It reads P(failure) after {cal['method']} calibration on the training "
            "traces (pooled over time, not conditioned on the attempt still running at t)"
        )
        lines.append(
            f"The stopping policy chosen on training ({stop['model']}, {stop['rule']}) against "
            f"its paper rule: {verdict}. {reads}; `stop_issue` is the issue's one-shot "
            "inequality, optimal only for a single abort-or-run-on decision (docs/stopping.md)."
        )
    calibrated = _calibration_finding(summary)
    deployed = _deployed_finding(summary)
    return lines + [x for x in (calibrated, deployed) if x]


def _deployed_finding(summary: dict[str, Any]) -> str | None:
    """The cross-fitted detectors against their single models, paper rule on both (None
    in metrics without them)."""
    versus = summary.get("deployed_vs_single") or {}
    if not versus:
        return None
    parts = [
        f"{name} {_verdict(d['eq1']['value_s'], *d['eq1']['ci_s'])}"
        for name, d in versus.items()
        if d["eq1"]["value_s"] is not None
    ]
    return (
        "The deployed cross-fitted detectors against their single zoo_train model, both "
        "with the paper's rule (paired Eq. 1 on the same verification episodes; what "
        "the fold ensemble or the refit itself changes, before any choice): "
        + "; ".join(parts)
        + "."
    )


def _policy(summary: dict[str, Any], model: str, rule: str) -> dict[str, Any]:
    """The metrics entry of `model`'s fitted policy `rule` ({} for a grid rule)."""
    return summary["models"][model].get("policies", {}).get(rule, {})


def _twins(summary: dict[str, Any]) -> list[tuple[str, str, dict[str, Any], dict[str, Any]]]:
    """(model, calibrated variant, its entry, its raw twin's entry) of every model."""
    return [
        (model, name, p, e["policies"][p["verification_intervals"]["vs_uncalibrated"]["policy"]])
        for model, e in summary["models"].items()
        for name, p in e.get("policies", {}).items()
        if "vs_uncalibrated" in (p.get("verification_intervals") or {})
    ]


def _calibration_finding(summary: dict[str, Any]) -> str | None:
    """The calibrated stopping variants against their raw twins (None without any)."""
    twins = _twins(summary)
    if not twins:
        return None
    chosen = {m: p["policy"]["calibrator"]["method"] for m, _, p, _ in twins}
    auto = any(p["policy"]["training_calibration"].get("method") == "auto" for *_, p, _ in twins)
    how = (
        "the candidate with the lowest cross-fitted Brier score on each model's training "
        "traces, a fold's choice and calibrator made without its fold; chosen: "
        + ", ".join(f"{m} {c}" for m, c in chosen.items())
        if auto
        else f"{twins[0][2]['policy']['calibrator']['method']} calibration fitted on each "
        "model's training traces, a fold's calibrator without its fold"
    )
    ece = {m: p["policy"]["training_calibration"] for m, _, p, _ in twins}
    ece_pairs = [(c["ece_window_oof"], c["ece_window_raw"]) for c in ece.values()]
    ece_pairs = [(a, b) for a, b in ece_pairs if None not in (a, b)]
    lower_ece = sum(a < b for a, b in ece_pairs)
    scored = [
        (p, raw) for *_, p, raw in twins if None not in (p["cv_makespan_s"], raw["cv_makespan_s"])
    ]
    lower_cv = sum(p["cv_makespan_s"] < raw["cv_makespan_s"] for p, raw in scored)
    diffs = [
        (f"{m} {n}", p["verification_intervals"]["vs_uncalibrated"]["eq1"]) for m, n, p, _ in twins
    ]
    ends = [(who, d["ci_s"]) for who, d in diffs if None not in d["ci_s"]]
    faster = [who for who, (_, hi) in ends if hi < 0]
    slower = [who for who, (lo, _) in ends if lo > 0]
    return (
        f"Calibrated variants (`_cal`: {how}; the final one applied once to "
        f"verification): the out-of-fold window ECE on training is lower than raw for "
        f"{lower_ece} of {len(ece_pairs)} models; {lower_cv} of {len(scored)} calibrated "
        "variants score lower on training CV than their raw twin. Against the raw twin on the "
        f"same verification episodes (paired Eq. 1), of {len(ends)} pairs {len(faster)} are "
        "faster with an interval below 0"
        + (f" ({', '.join(faster)})" if faster else "")
        + f" and {len(slower)} slower with an interval above 0"
        + (f" ({', '.join(slower)})" if slower else "")
        + "; the others are not distinguishable."
    )


def _crossfit_lines(summary: dict[str, Any]) -> list[str]:
    """The cross-fitted rows' protocol (none in metrics without them)."""
    n = summary["selection"].get("out_of_fold_attempts")
    if not n:
        return []
    return [
        "",
        f"Rows NAME@ensemble and NAME@refit: the same rules, policies and calibration "
        f"chosen on the out-of-fold traces of {n} training attempts (stage crossfit@NAME: "
        "each attempt scored by the fold model that never saw it), then judged once with "
        "the fold ensemble (mean P of the fold models) or the refit. The refit trains as "
        "zoo_train does, on every training attempt but the same seeded validation split "
        "it keeps for its checkpoint, so with an empty zoo.crossfit.budget it is the single "
        "model itself: NAME@refit is NAME with its rules chosen on the out-of-fold traces "
        "instead of its validation split. Their "
        "training score is on those attempts, not on a validation split, so the best "
        "detector is chosen among these rows only; their Δ is against their own "
        "paper rule. The `_cal` rows' calibrator is the candidate with the lowest "
        "cross-fitted Brier score on the training traces, a fold's choice made without it.",
    ]


def _section(summary: dict[str, Any], rows: list[dict[str, Any]]) -> Section:
    """The per-model table, with the protocol in words."""
    lines = [
        "Every model through one protocol: traces on the training experiment's held-out "
        "validation split (the split the training used), the rule (threshold θ, start "
        "offset after contact) chosen by cross-validation of Eq. 1's predicted makespan "
        "there, then reported once on the reactive verification set. Training score = CV "
        "estimate (CV rule) or validation makespan (paper rule, nothing chosen). The "
        f"authors' detector measured {_s(summary['measured_preemptive_s'], '.2f')} s in the "
        "preemptive experiment.",
        *_crossfit_lines(summary),
        "",
        "| model | rule | θ | start | period | training score (s) | verification Eq. 1 (s)"
        " | Eq. 1 95 % | replay (s) | replay 95 % | Δ Eq. 1 vs paper rule (s) | Δ 95 % "
        "| TP | FN | TN | FP | NCS | NCF | MTN (s) |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        theta = "—" if r["threshold"] is None else format(r["threshold"], ".4g")
        lines.append(
            f"| {r['model']} | {r['rule']} | {theta} | {r['start_offset_samples']} | "
            f"{r['decision_period']} | {_s(r['training_score_s'])} | "
            f"{_s(r['verification_eq1_s'])} | "
            f"{_ci(r['verification_eq1_ci_low_s'], r['verification_eq1_ci_high_s'])} | "
            f"{_s(r['verification_replay_s'])} | "
            f"{_ci(r['verification_replay_ci_low_s'], r['verification_replay_ci_high_s'])} | "
            f"{_s(r['vs_paper_eq1_s'])} | "
            f"{_ci(r['vs_paper_eq1_ci_low_s'], r['vs_paper_eq1_ci_high_s'])} | "
            f"{r['tp']} | {r['fn']} | {r['tn']} | {r['fp']} | "
            f"{r['ncs']} | {r['ncf']} | {_s(r['mtn_s'])} |"
        )
    best = summary["best"]
    if best is not None:
        lines += ["", f"Best by training score: **{best['model']}, {best['rule']} rule**."]
    lines += [line for finding in _findings(summary, rows) for line in ("", finding)]
    return Section("Model zoo and decision rules (stage zoo)", "\n".join(lines))


def fragment(metrics: dict[str, Any], params: dict[str, Any]) -> Fragment:
    """The stage's rows and section (`params` is not read: the metrics hold the protocol)."""
    summary = metrics[KEY]
    rows = table_rows(summary["models"].values())
    return Fragment(
        rows=_best_rows(summary)
        + _optimised_rows(summary, rows)
        + _policy_rows(summary)
        + zoo_days.day_rows(summary)
        + zoo_days.gap_row(summary),
        sections=[_section(summary, rows), *zoo_days.section(summary)],
    )
