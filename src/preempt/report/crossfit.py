"""Results rows and section of stage `crossfit`: out-of-fold coverage and calibration scores.

Reads the stage's metrics (`metrics["crossfit"]`, the parsed `metrics/crossfit/NAME.json`,
docs/crossfit.md): how many training attempts have an out-of-fold trace, and per
calibration method the cross-fitted Brier score and ECE (each fold's windows calibrated
by a calibrator fitted on the other folds'). `params` (`zoo.crossfit.budget`) says how
the fold models were trained: merged over the zoo's own training, a non-empty budget
makes them CI-sized stand-ins, so the section says their numbers show the machinery,
not a detector to report. Rows crossfit_oof_attempts, crossfit_{brier,ece}_window_METHOD
(METHOD `raw` for the identity map); a section with both levels and the calibrators.
"""

from __future__ import annotations

from typing import Any

from preempt.report.rows import Fragment, Row, Section

#: the metrics key this section reads (the report stage's `--input KEY=PATH`)
KEY = "crossfit"
#: a calibration method's name in row ids: the identity map is the raw model output
ROW_NAME = {"identity": "raw"}
#: the two scores with a row each, by their key in the metrics' `cross_fitted.LEVEL`
SCORES = {"brier": "Brier score", "ece": "ECE"}


def _s(x: float | None, fmt: str = ".4f") -> str:
    return "—" if x is None else format(x, fmt)


def methods(calibration: dict[str, Any]) -> list[str]:
    """The calibration methods the stage scored, in its order (the other keys are settings)."""
    return [m for m, entry in calibration.items() if isinstance(entry, dict)]


def flat_budget(budget: dict[str, Any], prefix: str = "") -> list[str]:
    """`key.path value` for each leaf of `zoo.crossfit.budget`, in its order."""
    out: list[str] = []
    for key, value in budget.items():
        path = f"{prefix}{key}"
        out += flat_budget(value, path + ".") if isinstance(value, dict) else [f"{path} {value}"]
    return out


def _span(values: list[Any], fmt: str) -> str:
    """`lo–hi` of the values, one number where they agree."""
    lo, hi = format(min(values), fmt), format(max(values), fmt)
    return lo if lo == hi else f"{lo}–{hi}"


def _folds_text(summary: dict[str, Any]) -> str:
    folds = summary["fold"]
    train = _span([f["train_attempts"] for f in folds], "d")
    val = _span([f["val_attempts"] for f in folds], "d")
    return f"each fold model trained on {train} attempts ({val} more for its checkpoint)"


def _budget(params: dict[str, Any]) -> dict[str, Any]:
    return params["zoo"]["crossfit"]["budget"] or {}


def stand_in_text(summary: dict[str, Any], params: dict[str, Any]) -> str:
    """What the fold models are: CI-sized stand-ins under a budget, else the zoo's own."""
    budget = _budget(params)
    if not budget:
        return (
            f"The fold models are trained as the zoo trains {summary['model']} "
            f"(zoo.crossfit.budget is empty; {_folds_text(summary)})."
        )
    return (
        "The fold models are CI-sized stand-ins (zoo.crossfit.budget: "
        f"{', '.join(flat_budget(budget))}; {_folds_text(summary)}), not the paper-size "
        "detector of the train stage: these numbers show the cross-fitting and "
        "calibration machinery at work, not a detector to report."
    )


def _caveat(params: dict[str, Any]) -> str:
    """The short form of `stand_in_text` for a row's note."""
    if _budget(params):
        return "CI-sized fold models (zoo.crossfit.budget): the machinery, not a detector"
    return "fold models trained as the zoo trains the model"


def _attempt_row(summary: dict[str, Any], params: dict[str, Any]) -> Row:
    return Row(
        "crossfit_oof_attempts",
        "training attempts with an out-of-fold trace (scored by a fold model that never saw them)",
        None,
        summary["attempts"],
        "count",
        f"{summary['model']}, {summary['folds']} outcome-stratified folds (seed "
        f"{summary['seed']}), {summary['failures']} failures, {summary['windows']} windows; "
        "without cross-fitting only the validation split is scored out of fit; "
        f"{_caveat(params)}",
    )


def _score_rows(summary: dict[str, Any], params: dict[str, Any]) -> list[Row]:
    """Per method: the window-level cross-fitted Brier score and ECE."""
    cal = summary["calibration"]
    out = []
    for method in methods(cal):
        window = cal[method]["cross_fitted"]["window"]
        name = ROW_NAME.get(method, method)
        raw = method == "identity"
        what = "raw P(failure)" if raw else f"P(failure) after {method} calibration"
        how = "no calibrator" if raw else "calibrator cross-fitted over the folds"
        for key, label in SCORES.items():
            out.append(
                Row(
                    f"crossfit_{key}_window_{name}",
                    f"out-of-fold {label} of {summary['model']}'s {what}, per window",
                    None,
                    window[key],
                    "1",
                    f"{how}; {cal['weighting']} weighting"
                    + (f", {cal['bins']} bins" if key == "ece" else "")
                    + f"; lower is better; {_caveat(params)}",
                )
            )
    return out


def _calibrator_text(c: dict[str, Any]) -> str:
    if c["method"] == "temperature":
        return f"T = {1.0 / c['slope']:.3g}"
    if c["method"] == "platt":
        return f"a = {c['slope']:.3g}, b = {c['intercept']:.3g}"
    if c["method"] == "isotonic":
        return f"{len(c['knots_x'])} knots"
    return "unchanged"


def _section(summary: dict[str, Any], params: dict[str, Any]) -> Section:
    """Both levels' scores and the calibrators, with the stand-in caveat."""
    cal, auc = summary["calibration"], summary["oof"]
    lines = [
        f"{summary['folds']}-fold cross-fit of {summary['model']} over {summary['attempts']} "
        f"training attempts ({summary['failures']} failures): every attempt scored by the "
        "fold model that never saw it. Out-of-fold AUC "
        f"{_s(auc['window_auc'], '.3f')} per window, {_s(auc['attempt_auc'], '.3f')} per "
        "attempt (training seconds: docs/timings.md). Scores cross-fitted: each fold's "
        "windows calibrated by a calibrator fitted on the other folds' windows "
        f"({cal['weighting']} weighting, ECE over {cal['bins']} bins); the calibrator column "
        "is the one fitted on all out-of-fold windows. Lower is better; a constant P(failure) "
        "of 0.5 scores a Brier score of 0.25.",
        "",
        stand_in_text(summary, params),
        "",
        "| calibration | window Brier | window ECE | window log loss | attempt Brier "
        "| attempt ECE | calibrator |",
        "|---|---|---|---|---|---|---|",
    ]
    for method in methods(cal):
        entry = cal[method]
        window, attempt = entry["cross_fitted"]["window"], entry["cross_fitted"]["attempt"]
        lines.append(
            f"| {ROW_NAME.get(method, method)} | {_s(window['brier'])} | {_s(window['ece'])} | "
            f"{_s(window['log_loss'])} | {_s(attempt['brier'])} | {_s(attempt['ece'])} | "
            f"{_calibrator_text(entry['calibrator'])} |"
        )
    return Section(
        f"Cross-fitting and calibration (stage crossfit@{summary['model']})", "\n".join(lines)
    )


def others(metrics: dict[str, Any]) -> list[dict[str, Any]]:
    """Every cross-fit's metrics: KEY first, then each `KEY_NAME` input in input order."""
    return [metrics[KEY]] + [v for k, v in metrics.items() if k.startswith(f"{KEY}_")]


def _model_line(summary: dict[str, Any]) -> str:
    """One model's row of the comparison: AUCs, cross-fitted window Brier per method and
    the method with the lowest."""
    cal, auc = summary["calibration"], summary["oof"]
    brier = {m: cal[m]["cross_fitted"]["window"]["brier"] for m in methods(cal)}
    ece = {m: cal[m]["cross_fitted"]["window"]["ece"] for m in methods(cal)}
    best = min(brier, key=lambda m: brier[m])
    cells = " | ".join(f"{_s(brier[m], '.3f')} / {_s(ece[m], '.3f')}" for m in brier)
    return (
        f"| {summary['model']} | {summary['attempts']} | "
        f"{_s(auc['window_auc'], '.3f')} | {_s(auc['attempt_auc'], '.3f')} | {cells} | "
        f"{ROW_NAME.get(best, best)} |"
    )


def _comparison(summaries: list[dict[str, Any]]) -> Section:
    """The cross-fits of every zoo model side by side (what the zoo's choice reads)."""
    names = methods(summaries[0]["calibration"])
    head = " | ".join(f"{ROW_NAME.get(m, m)} Brier / ECE" for m in names)
    lines = [
        "Every zoo model cross-fitted as the zoo trains it (stage crossfit@NAME): out-of-fold "
        "AUC and, per calibration method, the cross-fitted window Brier score / ECE "
        f"({summaries[0]['calibration']['weighting']} weighting). The zoo's NAME@ensemble and "
        "NAME@refit rows choose their rules, policies and calibration on these traces.",
        "",
        f"| model | attempts | window AUC | attempt AUC | {head} | lowest Brier |",
        "|---|---|---|---|" + "---|" * len(names) + "---|",
        *(_model_line(s) for s in summaries),
    ]
    return Section("Cross-fits of every zoo model", "\n".join(lines))


def fragment(metrics: dict[str, Any], params: dict[str, Any]) -> Fragment:
    """The coverage row, the window-level score rows and the section of the reference
    cross-fit (input KEY); with more cross-fits (inputs KEY_NAME) a comparison of all."""
    summary, every = metrics[KEY], others(metrics)
    sections = [_section(summary, params)]
    if len(every) > 1:
        sections.append(_comparison(every))
    return Fragment(
        rows=[_attempt_row(summary, params), *_score_rows(summary, params)], sections=sections
    )
