"""Stage `detect`: the paper's early-failure rule on held-out attempts, Eq. 1 from it.

Runs the trained detector (`--model`, the train stage's export) with the rule of
conf/detect on the `reactive` experiment (never used for training or model selection):
per-attempt decisions, the confusion matrix (TP, FN, TN, FP, NCS, NCF) and the mean
times MTS, MTF, MTN, MTP; the same on the training set, marked in-sample; the authors'
recorded detector reconstructed on the `preemptive` experiment, and how often ours
agrees with it on the same F/T streams; and Eq. 1's preemptive makespan predicted from
our confusion matrix and times, against the preemptive makespan measured by stage
experiment_stats. Then the model against the experiment (`preempt.detect.bounds`,
`preempt.detect.replay`): the counterfactual replay of the reactive episodes under our
detector, the reactive and oracle bounds (key `bounds`), Eq. 1 with the authors'
detector's statistics, and bootstrap intervals of every prediction (key
`model_vs_experiment`). Without --model only the authors' detector is reconstructed.
"""

from __future__ import annotations

import argparse
import json
import logging
from pathlib import Path
from typing import TYPE_CHECKING, Any

from preempt.paths import PARAMS_FILE, RESULTS_FRAGMENT_DIR, STORE_DIR

if TYPE_CHECKING:
    import pandas as pd

    from preempt.data.store import Store

log = logging.getLogger(__name__)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--store", type=Path, default=STORE_DIR, help="the Store (data/store)")
    parser.add_argument(
        "--model", type=Path, default=None, help="model.pt from `preempt train` (or its folder)"
    )
    parser.add_argument("--out", type=Path, default=Path("metrics/detect.json"), help="metrics")
    parser.add_argument(
        "--results", type=Path, default=RESULTS_FRAGMENT_DIR / "detect.json", help="results rows"
    )
    parser.add_argument(
        "--decisions",
        type=Path,
        default=Path("metrics/detect_decisions.csv"),
        help="per-attempt decisions table (CSV)",
    )
    parser.add_argument(
        "--experiment-stats",
        type=Path,
        default=Path("metrics/experiment_stats.json"),
        help="measured makespans (stage experiment_stats); Eq. 1's error needs it",
    )
    parser.add_argument(
        "--operating-point",
        type=Path,
        default=None,
        help="also write the predictor's operating point (makespan --operating-point JSON)",
    )
    parser.add_argument("--params", type=Path, default=PARAMS_FILE, help="params.yaml")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")


def _measured_preemptive(path: Path) -> float | None:
    if not path.is_file():
        log.warning("%s not found: Eq. 1's error is not computed (run experiment_stats)", path)
        return None
    try:
        value = json.loads(path.read_text())["preemptive"]["makespan_mean_s"]
    except (ValueError, KeyError, TypeError) as err:
        raise ValueError(
            f"{path}: expected preemptive.makespan_mean_s (stage experiment_stats): {err}"
        ) from err
    return float(value)


def _measured(path: Path) -> dict[str, Any]:
    """experiment_stats' measured means and bootstrap intervals, as far as present."""
    if not path.is_file():
        return {}
    stats = json.loads(path.read_text())
    out: dict[str, Any] = {}
    for exp in ("reactive", "preemptive"):
        block = stats.get(exp) or {}
        if "makespan_mean_s" in block:
            out[f"{exp}_s"] = float(block["makespan_mean_s"])
        if "makespan_mean_ci_s" in block:
            out[f"{exp}_ci_s"] = [float(x) for x in block["makespan_mean_ci_s"]]
    if "conventions" in stats:
        out["conventions"] = stats["conventions"]
    return out


def eq1_prediction(conf: Any) -> dict[str, float | None]:
    """Eq. 1 from a measured confusion matrix: derived (unit and zero step), and as printed.

    The derived form is Eq. 1's own chain (`apply_validity=False`): every FN and TN of a
    measured confusion matrix was decided before its attempt ended, so under preemption it
    is cut at its decision and restarts, whatever MTN is on average. The paper's validity
    rule (MTN >= MTS: FN averted) reasons about means only; it is reported beside.
    """
    import numpy as np

    from preempt.makespan.formulas import PAPER_STEP_S, eq1_printed, preemptive_array

    keys = ("eq1_printed_s", "derived_step1_s", "derived_step0_s", "derived_validity_rule_s")
    if conf.mts_s is None or conf.mtf_s is None:
        return dict.fromkeys(keys)
    r = conf.rates
    args = [r[k] for k in ("tp", "fn", "tn", "fp", "ncs", "ncf")]
    # no Neg decision at all: P_FN = P_TN = 0, so MTN's term vanishes (0 stands in for it)
    args += [conf.mts_s, conf.mtf_s, conf.mtn_s if conf.mtn_s is not None else 0.0]
    with np.errstate(divide="ignore", invalid="ignore"):  # no success at all: undefined
        values = dict(
            zip(
                keys,
                (
                    float(eq1_printed(*args)),
                    float(preemptive_array(*args, step_s=PAPER_STEP_S, apply_validity=False)),
                    float(preemptive_array(*args, step_s=0.0, apply_validity=False)),
                    float(preemptive_array(*args, step_s=PAPER_STEP_S, apply_validity=True)),
                ),
                strict=True,
            )
        )
    return {k: (v if np.isfinite(v) and v > 0 else None) for k, v in values.items()}


def operating_point(conf: Any, source: str) -> dict[str, Any] | None:
    """MTN and the conditional rates P(Pos | success) ... that `preempt makespan` reads.

    None without both successes and failures (the rates are undefined); `mtn_s` is None
    when the detector never said Neg (then no MTN exists to give).
    """
    c = conf.counts
    n_s, n_f = c["tp"] + c["fn"] + c["ncs"], c["tn"] + c["fp"] + c["ncf"]
    if n_s == 0 or n_f == 0:
        return None
    return {
        "source": source,
        "mtn_s": conf.mtn_s,
        "pos_given_success": c["tp"] / n_s,
        "neg_given_success": c["fn"] / n_s,
        "neg_given_failure": c["tn"] / n_f,
        "pos_given_failure": c["fp"] / n_f,
    }


def evaluate(
    params: dict[str, Any],
    store: Any,
    scorer: Any | None,
    measured_preemptive_s: float | None,
    progress: bool = False,
    measured: dict[str, Any] | None = None,
) -> tuple[dict[str, Any], Any, Any]:
    """All of the stage's numbers: (metrics, decisions table, results fragment).

    `measured`: experiment_stats' means and intervals (`_measured`), for the comparison
    of every prediction with the experiment (`preempt.detect.bounds`).
    """
    import pandas as pd

    from preempt import config
    from preempt.detect.confusion import Confusion
    from preempt.detect.offline import decide
    from preempt.detect.recorded import agreement, aligned_starts, reconstruct, summary
    from preempt.detect.rule import DecisionRule

    det = config.section(params, "detect")
    rule = DecisionRule.from_params(det, window=int(params["data"]["window"]))
    time_source = str(config.section(params, "stats", "time_source"))
    dt = float(config.section(params, "data", "sample_period_s"))
    experiment = str(det.get("experiment", "reactive"))
    in_sample = str(det.get("in_sample_experiment", "training"))
    recorded_exp = str(det.get("recorded_experiment", "preemptive"))
    metrics: dict[str, Any] = {
        "rule": {
            "threshold": rule.threshold,
            "comparison": ">=" if rule.inclusive else ">",
            "window": rule.window,
            "start": rule.start,
            "start_offset_samples": rule.start_offset_samples,
        },
        "time_source": time_source,
        "sample_period_s": dt,
    }
    tables = []

    rec_ids = store.ids(recorded_exp)
    rec = reconstruct(store, rec_ids, rule, time_source, dt)
    metrics["authors_detector"] = {
        "experiment": recorded_exp,
        **summary(rec),
        **_first_output_after_contact(store, rec, dt),
    }
    tables.append(rec.assign(source="authors", set=recorded_exp, in_sample=False))

    conf = held = None
    if scorer is not None:
        for name, exp, inside in (("held_out", experiment, False), ("in_sample", in_sample, True)):
            frame = decide(store, store.ids(exp), scorer, rule, time_source, dt, progress=progress)
            c = Confusion.from_frame(frame)
            metrics[name] = {"experiment": exp, "in_sample": inside, **c.as_dict()}
            tables.append(frame.assign(source="ours", set=exp, in_sample=inside))
            if not inside:
                conf, held = c, frame
        ours = decide(store, rec_ids, scorer, rule, time_source, dt, progress=progress)
        starts = aligned_starts(rec, rule.window)
        aligned = decide(store, rec_ids, scorer, rule, time_source, dt, starts, progress)
        metrics["agreement"] = {
            "experiment": recorded_exp,
            "rule_start": agreement(ours, rec),
            "aligned_to_recorded_start": agreement(aligned, rec),
        }
        tables.append(ours.assign(source="ours", set=recorded_exp, in_sample=False))
        pred = eq1_prediction(conf)
        err = None
        err = printed_err = None
        if pred["derived_step1_s"] is not None and measured_preemptive_s:
            err = 100.0 * (pred["derived_step1_s"] - measured_preemptive_s) / measured_preemptive_s
        if pred["eq1_printed_s"] is not None and measured_preemptive_s:
            printed_err = (
                100.0 * (pred["eq1_printed_s"] - measured_preemptive_s) / measured_preemptive_s
            )
        metrics["operating_point"] = operating_point(
            conf, f"stage detect: our detector on {experiment}"
        )
        metrics["eq1"] = {
            **pred,
            "measured_preemptive_s": measured_preemptive_s,
            "error_pct": err,
            "printed_error_pct": printed_err,
        }
        from preempt.detect.replay import InfiniteMakespanError

        try:
            versus = _model_vs_experiment(params, store, held, rec, rule, measured or {})
        except InfiniteMakespanError as err:  # every success cut: no replayed episode ends
            log.warning("no replay, bounds or intervals: %s", err)
        else:
            metrics["bounds"] = versus.pop("bounds")
            metrics["model_vs_experiment"] = versus
    decisions = pd.concat(tables, ignore_index=True)
    return metrics, decisions, results_fragment(metrics, conf)


def _model_vs_experiment(
    params: dict[str, Any],
    store: Any,
    held: Any,
    recorded: Any,
    rule: Any,
    measured: dict[str, Any],
) -> dict[str, Any]:
    """Replay, bounds, Eq. 1 with the authors' statistics, intervals (`detect.bounds`)."""
    from preempt import config
    from preempt.data.episodes import group_episodes
    from preempt.detect import bounds, replay
    from preempt.detect.confusion import sample_times

    det = config.section(params, "detect")
    time_source = str(config.section(params, "stats", "time_source"))
    dt = float(config.section(params, "data", "sample_period_s"))
    cfg = {"episodes": 10000, "replicates": 2000, "confidence": 0.95, **det.get("replay", {})}

    def episodes_of(exp: str) -> Any:
        return group_episodes(store.select(exp), time_source, dt).attempt_episode

    ids = held["attempt_id"].to_numpy()
    end = bounds.first_window_end_index(
        held["start_index"].to_numpy(), held["n_samples"].to_numpy(), rule.window
    )
    held = held.assign(first_window_end_s=sample_times(store, ids, end, time_source, dt))
    held = replay.order_by_episode(held, episodes_of(str(det.get("experiment", "reactive"))))
    recorded = replay.order_by_episode(
        recorded, episodes_of(str(det.get("recorded_experiment", "preemptive")))
    )
    return bounds.model_vs_experiment(held, recorded, measured, cfg, int(params["seed"]))


def results_fragment(metrics: dict[str, Any], conf: Any | None) -> Any:
    """The stage's rows (paper values from `preempt.paper`, None where it prints none)."""
    from preempt.paper import printed
    from preempt.results import Fragment, Row, Section

    rule = metrics["rule"]
    rule_text = (
        f"P {rule['comparison']} {rule['threshold']}, {rule['window']}-sample windows from "
        f"{rule['start']} + {rule['start_offset_samples']}; times from the attempt's first "
        f"sample ({metrics['time_source']})"
    )
    rows: list[Row] = []
    authors = metrics["authors_detector"]
    if conf is not None:
        held = metrics["held_out"]
        where = f"our detector on {held['experiment']} ({held['attempts']} attempts); {rule_text}"
        for cell in ("tp", "fn", "tn", "fp", "ncs", "ncf"):
            rows.append(
                Row(
                    f"confusion_{cell}",
                    f"{cell.upper()} count (P_{cell.upper()} = {conf.rates[cell]:.3f})",
                    None,
                    conf.counts[cell],
                    "count",
                    where + "; Fig. 2D, where the paper shows it, has no image in the source",
                )
            )
        times = (
            ("mts_s", "MTS: mean duration of true successes", None, conf.mts_s),
            ("mtf_s", "MTF: mean duration of true failures", None, conf.mtf_s),
            ("mtn_s", "MTN: mean time to a Neg decision (TN + FN)", printed("mtn_s"), conf.mtn_s),
            ("mtp_s", "MTP: mean time to a Pos decision (TP + FP)", None, conf.mtp_s),
        )
        for rid, quantity, paper, value in times:
            rows.append(Row(rid, quantity, paper, value, "s", where))
        eq1 = metrics["eq1"]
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
    if "model_vs_experiment" in metrics:
        rows.extend(_versus_rows(metrics["model_vs_experiment"], metrics["bounds"]))
    rows.append(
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
    )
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
                f"{authors['attempts_with_output_and_contact']} attempts with both; the text says "
                "7.0 s (one 350-sample window), the caption of Fig. 5 7.5 s",
            )
        )
    if conf is not None:
        agree = metrics["agreement"]["aligned_to_recorded_start"]
        rows.append(
            Row(
                "detector_agreement_pct",
                "our decisions equal to the authors' recorded ones (Pos / Neg / none)",
                None,
                agree["agreement_pct"],
                "%",
                f"{metrics['agreement']['experiment']}, our first window aligned to the robot's "
                f"first output; with the rule's start: "
                f"{_s(metrics['agreement']['rule_start']['agreement_pct'])} %; mean decision "
                f"time difference where both decided alike: {_s(agree['time_diff_mean_s'])} s",
            )
        )
    section = Section(
        "Early failure detection (stage detect)",
        "Rule: " + rule_text + ". The authors' recorded detector, reconstructed with the same "
        f"rule on {authors['experiment']}: MTN {_s(authors['mtn_s'])} s, preempted "
        f"{_s(authors['preempted_fraction'])}, non-classified "
        f"{_s(authors['non_classified_fraction'])} of attempts; its first output follows "
        f"our contact index by {_s(authors.get('first_output_after_contact_samples'))} samples "
        "(median), not the 350 of the paper's text.",
    )
    return Fragment(rows=rows, sections=[section])


def _first_output_after_contact(store: Store, rec: pd.DataFrame, dt: float) -> dict[str, Any]:
    """How long after first contact the robot's detector spoke first (median), which
    says where its first window began; the paper gives 7.0 s in the text, 7.5 s in a caption."""
    import numpy as np

    contact = store.attempts["contact_index"].to_numpy()[rec["attempt_id"].to_numpy()]
    first = rec["first_output_index"].to_numpy()
    both = (first >= 0) & (contact >= 0)
    if not both.any():
        return {"first_output_after_contact_samples": None, "first_output_after_contact_s": None}
    lag = float(np.median(first[both] - contact[both]))
    return {
        "first_output_after_contact_samples": lag,
        "first_output_after_contact_s": lag * dt,
        "attempts_with_output_and_contact": int(both.sum()),
    }


def _pct(x: float | None, ref: float | None) -> str:
    return "—" if x is None or not ref else f"{100.0 * (x - ref) / ref:+.2f} %"


def _ci(ci: list[float | None]) -> str:
    return "—" if ci[0] is None else f"[{ci[0]:.1f}, {ci[1]:.1f}]"


def _versus_rows(mve: dict[str, Any], bounds: dict[str, Any]) -> list[Any]:
    """Rows replay_makespan_mean_s, oracle_makespan_s, eq1_authors_detector_s."""
    from preempt.results import Row

    boot = mve["bootstrap"]
    ci_how = (
        f"{100 * boot['confidence']:.0f} % bootstrap CI over resampled episodes "
        f"({boot['replicates']} replicates x {boot['episodes_per_replicate']} episodes)"
    )
    measured = mve["measured"].get("preemptive_s")
    rep = mve["replay"]
    st, rs = rep["structure"], rep["resampled"]
    eq1 = mve["eq1_ours"]
    oracle = mve["oracle"]
    authors = mve["eq1_authors"]
    transfer = authors["with_reactive_mts_mtf"]
    return [
        Row(
            "replay_makespan_mean_s",
            "Counterfactual replay: reactive episodes under our detector, cut at the first Neg",
            None,
            st["expected_s"],
            "s",
            f"structure-preserving replay (real episodes; after a cut success, attempts drawn "
            f"from the pool), exact mean; {ci_how} {_ci(st['ci_s'])}, Monte Carlo mean "
            f"{_s(st['mc_mean_s'])}, SD {_s(st['mc_sd_s'])} s; fully resampled "
            f"{_s(rs['mc_mean_s'])} s {_ci(rs['ci_s'])} (same exact mean); vs Eq. 1 "
            f"continuous {_s(eq1['derived_step0_s']['value'])} s, unit step "
            f"{_s(eq1['derived_step1_s']['value'])} s (replay + 1 s per attempt: "
            f"{_s(rep['expected_step1_s'])} s); measured preemptive (authors' detector) "
            f"{_s(measured)} s",
        ),
        Row(
            "oracle_makespan_s",
            "Oracle bound: failures stopped at their first window's end, successes complete",
            None,
            oracle["value"],
            "s",
            f"reactive attempts, continuous time; {ci_how.split(' (')[0]} {_ci(oracle['ci_s'])}; "
            f"unit step {_s(oracle['step1_s'])} s; reactive bound {_s(bounds['reactive_s'])} s, "
            f"ours at the paper's rule {_s(bounds['ours_paper_rule_s'])} s, authors' measured "
            f"{_s(bounds['authors_measured_s'])} s",
        ),
        Row(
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
        ),
    ]


def _s(x: float | None) -> str:
    return "—" if x is None else f"{x:.4g}"


def _json_safe(obj: Any) -> Any:
    import math

    if isinstance(obj, dict):
        return {k: _json_safe(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_json_safe(v) for v in obj]
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def run(args: argparse.Namespace) -> int:
    from preempt import config, io
    from preempt.data.store import Store
    from preempt.detect.scorer import load_scorer

    params = config.load_params(args.params)
    store = Store.load(args.store)
    scorer = load_scorer(args.model) if args.model is not None else None
    if scorer is None:
        log.warning("no --model: only the authors' recorded detector is reconstructed")
    measured = _measured_preemptive(args.experiment_stats)
    metrics, decisions, fragment = evaluate(
        params,
        store,
        scorer,
        measured,
        progress=not args.no_progress,
        measured=_measured(args.experiment_stats),
    )
    io.write_json(args.out, _json_safe(metrics))
    with io.atomic_path(args.decisions) as tmp:
        decisions.to_csv(tmp, index=False)
    fragment.write(args.results)
    if args.operating_point is not None:
        op = metrics.get("operating_point")
        if op is None:
            raise SystemExit(
                f"{args.operating_point}: no operating point (needs --model, and successes "
                "and failures in the held-out experiment)"
            )
        io.write_json(args.operating_point, op)
    log.info("wrote %s, %s, %s", args.out, args.decisions, args.results)
    return 0
