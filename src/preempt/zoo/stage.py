"""Stage `zoo`: every model of the zoo through one protocol; the best detector.

Per model (params `zoo.models`; the paper FCN from the `train` stage's export, the others
from `zoo_train@NAME`): the paper's rule and the rule chosen by cross-validated Eq. 1
makespan on the training experiment's validation split (`preempt.zoo.evaluate`), each
reported once on the reactive verification set. The best detector is chosen by its
training score only (the CV estimate for a selected rule, the validation makespan for
the paper's fixed rule); the verification set never takes part in a choice.

Writes metrics/zoo.json (per model and rule: confusion, MTN/MTP, Eq. 1 on both sets),
metrics/zoo.csv (one row per model and rule), metrics/zoo_curves.json (makespan against
threshold, for fig_threshold) and the results fragment metrics/results/zoo.json (rows
best_detector, best_eq1_predicted_preemptive_s, optimised_threshold,
eq1_optimised_preemptive_s; a per-model section).
"""

from __future__ import annotations

import argparse
import logging
import time
from pathlib import Path
from typing import Any

from preempt.paths import PARAMS_FILE, RESULTS_FRAGMENT_DIR, STORE_DIR

log = logging.getLogger(__name__)

CSV_COLUMNS = (
    "model",
    "rule",
    "threshold",
    "start_offset_samples",
    "decision_period",
    "training_score_s",
    "training_validation_eq1_s",
    "verification_eq1_s",
    "verification_eq1_printed_s",
    "tp",
    "fn",
    "tn",
    "fp",
    "ncs",
    "ncf",
    "mtn_s",
    "mtp_s",
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--store", type=Path, default=STORE_DIR, help="the Store (data/store)")
    parser.add_argument(
        "--train-model", type=Path, default=Path("models"), help="the train stage's export dir"
    )
    parser.add_argument(
        "--zoo-dir", type=Path, default=Path("models_zoo"), help="zoo_train exports (NAME/)"
    )
    parser.add_argument(
        "--experiment-stats",
        type=Path,
        default=Path("metrics/experiment_stats.json"),
        help="measured preemptive makespan (the authors' detector)",
    )
    parser.add_argument("--out", type=Path, default=Path("metrics/zoo.json"), help="metrics")
    parser.add_argument("--table", type=Path, default=Path("metrics/zoo.csv"), help="CSV table")
    parser.add_argument(
        "--curves", type=Path, default=Path("metrics/zoo_curves.json"), help="fig_threshold data"
    )
    parser.add_argument(
        "--results", type=Path, default=RESULTS_FRAGMENT_DIR / "zoo.json", help="results rows"
    )
    parser.add_argument("--params", type=Path, default=PARAMS_FILE, help="params.yaml")
    parser.add_argument(
        "--models", nargs="*", default=None, help="only these zoo models (default zoo.models)"
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")


def _score(entry: dict[str, Any], rule: str) -> float | None:
    """The training-only score that picks the best detector."""
    if rule == "cv_rule":
        return entry["cv_rule"]["cv_makespan_s"]
    return entry["paper_rule"]["training_validation"]["eq1"]["derived_step1_s"]


def table_rows(entries: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """One row per (model, rule) for metrics/zoo.csv."""
    rows = []
    for e in entries:
        for rule in ("paper_rule", "cv_rule"):
            r = e[rule]
            ver = r["verification"]
            rows.append(
                {
                    "model": e["model"],
                    "rule": "paper" if rule == "paper_rule" else "cv",
                    "threshold": r["threshold"],
                    "start_offset_samples": r["start_offset_samples"],
                    "decision_period": e["decision_period"],
                    "training_score_s": _score(e, rule),
                    "training_validation_eq1_s": r["training_validation"]["eq1"]["derived_step1_s"],
                    "verification_eq1_s": ver["eq1"]["derived_step1_s"],
                    "verification_eq1_printed_s": ver["eq1"]["eq1_printed_s"],
                    **{k: ver["counts"][k] for k in ("tp", "fn", "tn", "fp", "ncs", "ncf")},
                    "mtn_s": ver["mtn_s"],
                    "mtp_s": ver["mtp_s"],
                }
            )
    return rows


def best_of(rows: list[dict[str, Any]]) -> dict[str, Any] | None:
    """The (model, rule) with the smallest training score (ties: first in table order)."""
    scored = [r for r in rows if r["training_score_s"] is not None]
    return min(scored, key=lambda r: r["training_score_s"]) if scored else None


def _s(x: float | None, fmt: str = ".1f") -> str:
    return "—" if x is None else format(x, fmt)


def _rule_text(r: dict[str, Any]) -> str:
    return f"θ {r['threshold']:.4g}, start +{r['start_offset_samples']} samples"


def results_fragment(
    summary: dict[str, Any], rows: list[dict[str, Any]], measured_s: float | None
) -> Any:
    """Rows best_detector, best_eq1_predicted_preemptive_s, optimised_threshold,
    eq1_optimised_preemptive_s and the per-model section."""
    from preempt.paper import printed
    from preempt.results import Fragment, Row, Section

    paper_ms = printed("preemptive_makespan_mean_s")
    best = summary["best"]
    sel = summary["selection"]
    protocol = (
        f"chosen on the training experiment only ({sel['validation_attempts']} held-out "
        f"validation attempts, {sel['folds']}-fold CV of Eq. 1 derived, unit step)"
    )
    out: list[Row] = []
    if best is not None:
        rule = "the paper's rule" if best["rule"] == "paper" else "CV-selected rule"
        out.append(
            Row(
                "best_detector",
                "best detector of the zoo: its predicted makespan on training (the choice's score)",
                None,
                best["training_score_s"],
                "s",
                f"{best['model']} with {rule} ({_rule_text(best)}, decision every "
                f"{best['decision_period']} step(s)); score = "
                + (
                    "validation makespan (fixed rule, nothing chosen)"
                    if best["rule"] == "paper"
                    else "CV estimate (pooled out-of-fold decisions)"
                )
                + f"; {protocol}",
            )
        )
        out.append(
            Row(
                "best_eq1_predicted_preemptive_s",
                "Eq. 1 (derived, unit step) makespan of the best detector, reactive verification",
                paper_ms,
                best["verification_eq1_s"],
                "s",
                f"{best['model']}, {_rule_text(best)}; paper column: the authors' detector, "
                f"measured in the preemptive experiment (experiment_stats: {_s(measured_s, '.2f')}"
                " s); lower is better",
            )
        )
    fcn = summary.get("from_train_stage")
    fcn_cv = next((r for r in rows if r["model"] == fcn and r["rule"] == "cv"), None)
    if fcn_cv is not None:
        out.append(
            Row(
                "optimised_threshold",
                f"{fcn}'s makespan-optimal threshold (CV on training)",
                None,
                fcn_cv["threshold"],
                "probability",
                f"start +{fcn_cv['start_offset_samples']} samples after contact; {protocol}; "
                "the paper's rule is 0.90 from the first window",
            )
        )
        out.append(
            Row(
                "eq1_optimised_preemptive_s",
                f"Eq. 1 (derived, unit step) makespan of {fcn} with its optimised rule, reactive "
                "verification",
                paper_ms,
                fcn_cv["verification_eq1_s"],
                "s",
                f"{_rule_text(fcn_cv)}; CV estimate on training {_s(fcn_cv['training_score_s'])} s;"
                " paper column: the authors' detector's measured preemptive makespan",
            )
        )
    lines = [
        "Every model through one protocol: traces on the training experiment's held-out "
        "validation split (the split the training used), the rule (threshold θ, start "
        "offset after contact) chosen by cross-validation of Eq. 1's predicted makespan "
        "there, then reported once on the reactive verification set. Training score = CV "
        "estimate (CV rule) or validation makespan (paper rule, nothing chosen). The "
        f"authors' detector measured {_s(measured_s, '.2f')} s in the preemptive experiment.",
        "",
        "| model | rule | θ | start | period | training score (s) | verification Eq. 1 (s)"
        " | TP | FN | TN | FP | NCS | NCF | MTN (s) |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['model']} | {r['rule']} | {r['threshold']:.4g} | {r['start_offset_samples']} | "
            f"{r['decision_period']} | {_s(r['training_score_s'])} | "
            f"{_s(r['verification_eq1_s'])} | {r['tp']} | {r['fn']} | {r['tn']} | {r['fp']} | "
            f"{r['ncs']} | {r['ncf']} | {_s(r['mtn_s'])} |"
        )
    if best is not None:
        lines += ["", f"Best by training score: **{best['model']}, {best['rule']} rule**."]
    return Fragment(
        rows=out, sections=[Section("Model zoo and decision rules (stage zoo)", "\n".join(lines))]
    )


def run(args: argparse.Namespace) -> int:
    import pandas as pd

    from preempt import config, io
    from preempt.data.store import Store
    from preempt.detect.scorer import load_scorer
    from preempt.detect.stage import _json_safe, _measured_preemptive
    from preempt.zoo.evaluate import evaluate_model, subsample
    from preempt.zoo.params import model_params

    params = config.load_params(args.params)
    zoo = config.section(params, "zoo")
    det = config.section(params, "detect")
    names = list(args.models) if args.models else list(zoo["models"])
    store = Store.load(args.store)
    seed = int(zoo["selection"].get("seed", params["seed"]))
    ver_all = store.ids(str(det.get("experiment", "reactive")))
    ver_success = store.attempts.loc[ver_all, "success"].to_numpy(dtype=bool)
    ver_ids = subsample(ver_all, ver_success, zoo.get("max_attempts"), seed)
    measured = _measured_preemptive(args.experiment_stats)

    entries, walls = [], {}
    for name in names:
        t0 = time.perf_counter()
        if name == zoo.get("from_train_stage"):
            eff, path = params, args.train_model
            trained = str(params["model"]["name"])
            if trained != name:
                log.warning(
                    "the train stage's model is %s, not %s: reported as such", trained, name
                )
                name = trained
        else:
            eff, path = model_params(params, name), args.zoo_dir / name
        scorer = load_scorer(path)
        entry = evaluate_model(name, scorer, store, eff, ver_ids, progress=not args.no_progress)
        entry["source"] = str(path)
        walls[name] = time.perf_counter() - t0
        entry["wall_s"]["total"] = walls[name]
        entries.append(entry)

    rows = table_rows(entries)
    best = best_of(rows)
    val_n = len(entries[0]["validation_attempts"]) if entries else 0
    summary = {
        "from_train_stage": zoo.get("from_train_stage"),
        "selection": {
            "validation_attempts": val_n,
            "verification_attempts": int(ver_ids.size),
            "folds": int(zoo["selection"]["folds"]),
            "seed": seed,
            "objective": "Eq. 1 derived chain, unit step, apply_validity=False",
        },
        "measured_preemptive_s": measured,
        "best": best,
    }
    metrics = {
        **summary,
        "models": {e["model"]: {k: v for k, v in e.items() if k != "curves"} for e in entries},
    }
    curves = {
        "measured_preemptive_s": measured,
        "best": best,
        "from_train_stage": summary["from_train_stage"],
        "models": {
            e["model"]: {
                "curves": e["curves"],
                "decision_period": e["decision_period"],
                "paper_rule": _point(e["paper_rule"]),
                "cv_rule": _point(e["cv_rule"]),
            }
            for e in entries
        },
    }
    io.write_json(args.out, _json_safe(metrics))
    io.write_json(args.curves, _json_safe(curves))
    with io.atomic_path(args.table) as tmp:
        pd.DataFrame(rows, columns=list(CSV_COLUMNS)).to_csv(tmp, index=False)
    results_fragment(summary, rows, measured).write(args.results)
    log.info(
        "zoo: best %s (%s rule): training %s s, verification %s s; wrote %s, %s, %s, %s",
        best and best["model"],
        best and best["rule"],
        best and best["training_score_s"],
        best and best["verification_eq1_s"],
        args.out,
        args.table,
        args.curves,
        args.results,
    )
    return 0


def _point(rule: dict[str, Any]) -> dict[str, Any]:
    return {
        "threshold": rule["threshold"],
        "start_offset_samples": rule["start_offset_samples"],
        "verification_s": rule["verification"]["eq1"]["derived_step1_s"],
        "training_validation_s": rule["training_validation"]["eq1"]["derived_step1_s"],
        "cv_s": rule.get("cv_makespan_s"),
    }
