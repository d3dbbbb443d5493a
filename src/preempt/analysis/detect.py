"""The numbers of stage `detect`: the paper's early-failure rule on held-out attempts.

Runs a trained detector with the rule of params `detect` on the `detect.experiment`
attempts (reactive: never used for training or model selection): per-attempt decisions,
the confusion matrix (TP, FN, TN, FP, NCS, NCF) and the mean times MTS, MTF, MTN, MTP;
the same on the `detect.in_sample_experiment` attempts, marked in-sample; the authors'
recorded detector reconstructed on the `detect.recorded_experiment` attempts, and how
often ours agrees with it on the same F/T streams; Eq. 1's preemptive makespan from our
confusion matrix and times (`preempt.makespan.measured`) against the measured preemptive
makespan of stage experiment_stats. Then the model against the experiment
(`preempt.analysis.bounds`, `preempt.analysis.replay`): the counterfactual replay of the
reactive episodes under our detector, the reactive and oracle bounds (key `bounds`),
Eq. 1 with the authors' detector's statistics, and bootstrap intervals of every
prediction (key `model_vs_experiment`). Without a scorer only the authors' detector is
reconstructed. `preempt.report.detect` writes the rows.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from preempt import config
from preempt.analysis import bounds, replay
from preempt.data.episodes import group_episodes
from preempt.data.store import Store
from preempt.detect.confusion import Confusion, sample_times
from preempt.detect.offline import decide
from preempt.detect.recorded import agreement, aligned_starts, reconstruct, summary
from preempt.detect.rule import DecisionRule
from preempt.detect.scorer import Scorer
from preempt.makespan.measured import eq1_prediction

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class Settings:
    """What the stage reads of params: the rule, the time convention, the experiments."""

    rule: DecisionRule
    time_source: str
    sample_period_s: float
    experiment: str
    in_sample_experiment: str
    recorded_experiment: str
    replay: dict[str, Any]
    seed: int

    @classmethod
    def from_params(cls, params: dict[str, Any]) -> Settings:
        det = config.section(params, "detect")
        return cls(
            rule=DecisionRule.from_params(det, window=int(params["data"]["window"])),
            time_source=str(config.section(params, "stats", "time_source")),
            sample_period_s=float(config.section(params, "data", "sample_period_s")),
            experiment=str(det["experiment"]),
            in_sample_experiment=str(det["in_sample_experiment"]),
            recorded_experiment=str(det["recorded_experiment"]),
            replay=dict(det["replay"]),
            seed=int(config.section(params, "seed")),
        )


def operating_point(conf: Confusion, source: str) -> dict[str, Any] | None:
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


def _error_pct(predicted: float | None, measured: float | None) -> float | None:
    """Relative error of a prediction (%), None without either number."""
    if predicted is None or not measured:
        return None
    return 100.0 * (predicted - measured) / measured


def eq1_block(conf: Confusion, measured_preemptive_s: float | None) -> dict[str, Any]:
    """Key `eq1`: every form of Eq. 1 at our matrix and the errors against the measured
    preemptive makespan (derived unit step: `error_pct`; as printed: `printed_error_pct`)."""
    pred = eq1_prediction(conf.eq1_args(mtn_if_no_neg_s=0.0))  # no Neg: its terms vanish
    return {
        **pred,
        "measured_preemptive_s": measured_preemptive_s,
        "error_pct": _error_pct(pred["derived_step1_s"], measured_preemptive_s),
        "printed_error_pct": _error_pct(pred["eq1_printed_s"], measured_preemptive_s),
    }


def rule_metrics(rule: DecisionRule, time_source: str, dt: float) -> dict[str, Any]:
    """The rule and the time convention, as the metrics record them."""
    return {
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


def _ours(
    cfg: Settings, store: Store, scorer: Scorer, rec: pd.DataFrame, progress: bool
) -> tuple[dict[str, Any], list[pd.DataFrame], Confusion, pd.DataFrame]:
    """Our detector: held-out and in-sample matrices, agreement with the authors'.

    Returns (metrics, decision tables, the held-out matrix, its decisions).
    """
    rule, source, dt = cfg.rule, cfg.time_source, cfg.sample_period_s
    metrics: dict[str, Any] = {}
    tables = []
    sets = (("held_out", cfg.experiment, False), ("in_sample", cfg.in_sample_experiment, True))
    for name, exp, inside in sets:
        frame = decide(store, store.ids(exp), scorer, rule, source, dt, progress=progress)
        metrics[name] = {
            "experiment": exp,
            "in_sample": inside,
            **Confusion.from_frame(frame).as_dict(),
        }
        tables.append(frame.assign(source="ours", set=exp, in_sample=inside))
    rec_ids = store.ids(cfg.recorded_experiment)
    ours = decide(store, rec_ids, scorer, rule, source, dt, progress=progress)
    starts = aligned_starts(rec, rule.window)
    aligned = decide(store, rec_ids, scorer, rule, source, dt, starts, progress)
    metrics["agreement"] = {
        "experiment": cfg.recorded_experiment,
        "rule_start": agreement(ours, rec),
        "aligned_to_recorded_start": agreement(aligned, rec),
    }
    tables.append(ours.assign(source="ours", set=cfg.recorded_experiment, in_sample=False))
    return metrics, tables


def evaluate(
    params: dict[str, Any],
    store: Store,
    scorer: Scorer | None,
    measured_preemptive_s: float | None,
    measured: dict[str, Any],
    progress: bool = False,
) -> tuple[dict[str, Any], pd.DataFrame]:
    """All of the stage's numbers: (metrics, per-attempt decisions table).

    `measured`: experiment_stats' means and intervals
    (`preempt.analysis.measured.measured_makespans`), for the comparison of every
    prediction with the experiment (`preempt.analysis.bounds`).
    """
    cfg = Settings.from_params(params)
    metrics = rule_metrics(cfg.rule, cfg.time_source, cfg.sample_period_s)
    rec_ids = store.ids(cfg.recorded_experiment)
    rec = reconstruct(store, rec_ids, cfg.rule, cfg.time_source, cfg.sample_period_s)
    metrics["authors_detector"] = {
        "experiment": cfg.recorded_experiment,
        **summary(rec),
        **first_output_after_contact(store, rec, cfg.sample_period_s),
    }
    tables = [rec.assign(source="authors", set=cfg.recorded_experiment, in_sample=False)]
    if scorer is not None:
        ours, our_tables = _ours(cfg, store, scorer, rec, progress)
        metrics |= ours
        tables += our_tables
        held = our_tables[0]
        conf = Confusion.from_frame(held)
        metrics["operating_point"] = operating_point(
            conf, f"stage detect: our detector on {cfg.experiment}"
        )
        metrics["eq1"] = eq1_block(conf, measured_preemptive_s)
        try:
            versus = model_vs_experiment(cfg, store, held, rec, measured)
        except replay.InfiniteMakespanError as err:  # every success cut: no episode ends
            log.warning("no replay, bounds or intervals: %s", err)
        else:
            metrics["bounds"] = versus.pop("bounds")
            metrics["model_vs_experiment"] = versus
    return metrics, pd.concat(tables, ignore_index=True)


def model_vs_experiment(
    cfg: Settings,
    store: Store,
    held: pd.DataFrame,
    recorded: pd.DataFrame,
    measured: dict[str, Any],
) -> dict[str, Any]:
    """Replay, bounds, Eq. 1 with the authors' statistics, intervals (`analysis.bounds`)."""

    def episodes_of(exp: str) -> Any:
        frame = store.select(exp)
        return group_episodes(frame, cfg.time_source, cfg.sample_period_s).attempt_episode

    ids = held["attempt_id"].to_numpy()
    end = bounds.first_window_end_index(
        held["start_index"].to_numpy(), held["n_samples"].to_numpy(), cfg.rule.window
    )
    times = sample_times(store, ids, end, cfg.time_source, cfg.sample_period_s)
    held = replay.order_by_episode(
        held.assign(first_window_end_s=times), episodes_of(cfg.experiment)
    )
    recorded = replay.order_by_episode(recorded, episodes_of(cfg.recorded_experiment))
    return bounds.model_vs_experiment(held, recorded, measured, cfg.replay, cfg.seed)


def first_output_after_contact(store: Store, rec: pd.DataFrame, dt: float) -> dict[str, Any]:
    """How long after first contact the robot's detector spoke first (median), which
    says where its first window began; the paper gives 7.0 s in the text, 7.5 s in a caption."""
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
