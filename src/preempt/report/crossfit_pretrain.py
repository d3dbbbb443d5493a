"""Results rows and section of stage `crossfit_pretrain`: does pretraining on the simulator help?

Reads the stage's metrics (`metrics["pretrain"]`, metrics/crossfit_pretrain/NAME.json):
the simulated attempts pretrained on, the out-of-fold AUCs with and without pretraining,
and the paired differences (pretrained − from scratch) of Eq. 1 with the paper's rule on
the out-of-fold traces and, with the fold ensembles, on verification. Rows
pretrain_sim_attempts, pretrain_oof_window_auc, pretrain_vs_base_oof_eq1_s,
pretrain_vs_base_eq1_s, built as the extra-data ablation's (`preempt.report.paired`).
"""

from __future__ import annotations

from typing import Any

from preempt.report.paired import Arm, comparison_rows, comparison_section, fmt_s
from preempt.report.rows import Fragment, Row, Section

#: the metrics key this section reads (not `crossfit_*`: those are the zoo's cross-fits)
KEY = "pretrain"

PRETRAINED = Arm(
    "pretrained",
    "pretrain",
    "pretrained on the simulator's attempts",
    "from scratch",
    "pretrained minus from scratch",
    ("from scratch", "pretrained"),
)


def _source(m: dict[str, Any]) -> str:
    """Where the pretrained weights come from (no seconds: they are the timings table's)."""
    p = m["pretrain"]
    return (
        f"{p['sim_attempts']} simulated training attempts ({p['sim_successes']} successes) "
        f"of stage collect; {p['epochs']} epochs there, best at "
        f"{p['best_epoch']}, window AUC {fmt_s(p.get('val_window_auc'), '.3f')} on its own "
        "simulated validation attempts"
    )


def _rows(m: dict[str, Any]) -> list[Row]:
    attempts = Row(
        "pretrain_sim_attempts",
        f"simulated attempts {m['model']} is pretrained on before every fold's fit",
        None,
        m["pretrain"]["sim_attempts"],
        "count",
        _source(m),
    )
    return [attempts, *comparison_rows(m, PRETRAINED)]


def _section(m: dict[str, Any]) -> Section:
    intro = (
        f"Pretraining {m['model']} on the simulator (issue 17's ablation): {_source(m)}. "
        f"Its weights start every fold's fit of the same {m['folds']}-fold cross-fit as "
        "stage crossfit's, with the same epochs on the real attempts; the standardisation "
        "is each fold's own. Both cross-fits score the same training attempts out of fold "
        "and their fold ensembles the same verification attempts."
    )
    title = f"Pretraining on the simulator (stage crossfit_pretrain@{m['model']})"
    return comparison_section(m, PRETRAINED, title, intro)


def fragment(metrics: dict[str, Any], params: dict[str, Any]) -> Fragment:
    """The four rows and the section (`params` is not read)."""
    m = metrics[KEY]
    return Fragment(rows=_rows(m), sections=[_section(m)])
