"""What a trained detector buys downstream: the paper's rule and Eq. 1 on held-out attempts.

Per-window and per-attempt AUCs say how well a network ranks windows; the paper's point
is the makespan. So an evaluation stage (`ablation_eval`: every job of the training
ablation) runs an exported detector (`preempt.detect.scorer.load_scorer`, its decision
period included) with the paper's early-failure rule (params `detect`) on

- the validation attempts (the held-out share of the `training` experiment, the data the
  best checkpoint was chosen on, as the fit recorded them), keys `val_detect_*`,
  `val_eq1_*`: what the ablation compares;
- the `detect.experiment` attempts (reactive verification), keys `test_*`: the held-out
  *test* set, never used for training or selection; reported, not compared on.

From the decisions: the confusion counts (TP, FN, TN, FP, NCS, NCF), MTS, MTF, MTN, and
Eq. 1's predicted preemptive makespan in the form of results row
`eq1_predicted_preemptive_s` (the derived chain, unit step, `apply_validity=False`),
beside the reactive makespan of the same attempts (derived Eq. 9, unit step) and the
saving. The decisions and bookkeeping are `preempt.detect`'s (offline evaluation,
confusion), the forms `preempt.makespan.measured`'s; this module only glues them.
"""

from __future__ import annotations

import logging
from typing import Any

import numpy as np

from preempt.columns import OUTCOMES as CELLS
from preempt.detect.confusion import Confusion
from preempt.detect.offline import decide
from preempt.detect.rule import DecisionRule
from preempt.makespan.measured import eq1_prediction, eq9_forms, positive

log = logging.getLogger(__name__)


def makespans(conf: Confusion) -> dict[str, float | None]:
    """Eq. 1 (derived, unit step, no validity rule) and Eq. 9 (derived, unit step) from a
    confusion matrix; None where undefined (no success, no failure)."""
    args = conf.eq1_args(mtn_if_no_neg_s=0.0)  # no Neg at all: its terms vanish
    if args is None:
        return {"eq1_preemptive_s": None, "eq9_reactive_s": None, "eq1_saving_pct": None}
    r = conf.rates
    pre = eq1_prediction(args)["derived_step1_s"]
    eq9 = eq9_forms(r["tp"] + r["fn"] + r["ncs"], conf.mts_s, conf.mtf_s, ["derived_step1"])
    rea = positive(eq9["derived_step1"])
    both = pre is not None and rea is not None
    return {
        "eq1_preemptive_s": pre,
        "eq9_reactive_s": rea,
        "eq1_saving_pct": 100.0 * (rea - pre) / rea if both else None,  # type: ignore[operator]
    }


def evaluate_set(
    params: dict[str, Any], store: Any, scorer: Any, attempt_ids: np.ndarray, prefix: str
) -> dict[str, Any]:
    """Rule decisions on `attempt_ids` -> flat `<prefix>detect_*` / `<prefix>eq1_*` metrics."""
    rule = DecisionRule.from_params(params["detect"], window=int(params["data"]["window"]))
    time_source = str(params["stats"]["time_source"])
    dt = float(params["data"]["sample_period_s"])
    frame = decide(store, np.asarray(attempt_ids, dtype=np.int64), scorer, rule, time_source, dt)
    conf = Confusion.from_frame(frame)
    out: dict[str, Any] = {f"{prefix}detect_attempts": conf.attempts}
    out |= {f"{prefix}detect_{c}": conf.counts[c] for c in CELLS}
    out |= {
        f"{prefix}detect_mts_s": conf.mts_s,
        f"{prefix}detect_mtf_s": conf.mtf_s,
        f"{prefix}detect_mtn_s": conf.mtn_s,
    }
    out |= {f"{prefix}{k}": v for k, v in makespans(conf).items()}
    return out


def evaluate(
    params: dict[str, Any], store: Any, scorer: Any, val_attempt_ids: np.ndarray
) -> dict[str, Any]:
    """Downstream metrics of a detector `scorer` (see the module docstring): the rule of
    params `detect` on the validation attempts and on `detect.experiment`."""
    det = params["detect"]
    experiment = str(det["experiment"])
    out: dict[str, Any] = {
        "detect_threshold": float(det["threshold"]),
        "detect_inclusive": bool(det["inclusive"]),
        **evaluate_set(params, store, scorer, val_attempt_ids, "val_"),
        "test_experiment": experiment,  # held out: never used for training or selection
        **evaluate_set(params, store, scorer, store.ids(experiment), "test_"),
    }
    log.info(
        "downstream (rule P > %s): validation Eq. 1 %s s (Eq. 9 %s s); test (%s) Eq. 1 %s s",
        det["threshold"],
        _fmt(out["val_eq1_preemptive_s"]),
        _fmt(out["val_eq9_reactive_s"]),
        experiment,
        _fmt(out["test_eq1_preemptive_s"]),
    )
    return out


def _fmt(x: float | None) -> str:
    return "—" if x is None else f"{x:.4g}"
