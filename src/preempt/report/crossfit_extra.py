"""Results rows and section of stage `crossfit_extra`: does extra training data help?

Reads the stage's metrics (`metrics["extra_data"]`, metrics/crossfit_extra/NAME.json,
`preempt.analysis.extra_data`): the extra attempts, the out-of-fold AUCs with and
without them, and the paired differences (extra − base) of Eq. 1 with the paper's rule
on the out-of-fold traces and, with the fold ensembles, on verification. Rows
extra_data_attempts, extra_data_oof_window_auc, extra_data_vs_base_oof_eq1_s,
extra_data_vs_base_eq1_s; a section with the selection bias in words.
"""

from __future__ import annotations

from typing import Any

from preempt.report.paired import Arm, comparison_rows, comparison_section
from preempt.report.rows import Fragment, Row, Section

#: the metrics key this section reads (not `crossfit_*`: those are the zoo's cross-fits)
KEY = "extra_data"

EXTRA = Arm(
    "extra",
    "extra_data",
    "trained with the extra attempts",
    "without them",
    "with minus without the extra attempts",
    ("without", "with"),
)


def _bias(m: dict[str, Any]) -> str:
    e = m["extra"]
    return (
        f"{e['attempts']} attempts of the {e['experiment']} experiment that its recorded "
        f"detector did not preempt ({e['successes']} successes, {e['failures']} failures): "
        "its caught failures are missing, so the extra failures are those that looked "
        "like successes to it"
    )


def _rows(m: dict[str, Any]) -> list[Row]:
    name = m["model"]
    attempts = Row(
        "extra_data_attempts",
        f"extra training attempts in every fold of {name}'s cross-fit",
        None,
        m["extra"]["attempts"],
        "count",
        _bias(m),
    )
    return [attempts, *comparison_rows(m, EXTRA)]


def _section(m: dict[str, Any]) -> Section:
    intro = (
        f"Extra training data for {m['model']} (issue 17's ablation): {_bias(m)}. They join "
        f"every fold's training of the {m['folds']}-fold cross-fit and are never held out, "
        "so both cross-fits score the same training attempts out of fold; their fold "
        "ensembles are judged on the same verification attempts."
    )
    title = f"Extra training data (stage crossfit_extra@{m['model']})"
    return comparison_section(m, EXTRA, title, intro)


def fragment(metrics: dict[str, Any], params: dict[str, Any]) -> Fragment:
    """The four rows and the section (`params` is not read)."""
    m = metrics[KEY]
    return Fragment(rows=_rows(m), sections=[_section(m)])
