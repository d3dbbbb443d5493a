"""The shared shape of an ablation's report: one arm against its base, paired.

The ablations of stages crossfit_extra and crossfit_pretrain both compare a cross-fit's
arm with the plain cross-fit of the same folds (`preempt.analysis.extra_data.compare`:
keys `base`, ARM and `ARM_minus_base`). Each names its arm with an `Arm`; the out-of-fold
AUC row, the two paired Eq. 1 rows, the cost sentence and the table are built here.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from preempt.report.rows import Row, Section


@dataclass(frozen=True)
class Arm:
    """How an ablation's arm is named: its metrics key, row-id prefix and words."""

    key: str  # the arm's key in the metrics (`preempt.analysis.extra_data.compare`)
    prefix: str  # results row ids start with it
    trained: str  # "trained with the extra attempts"
    without: str  # what the base is called in a note: "without them"
    difference: str  # "with minus without the extra attempts"
    columns: tuple[str, str]  # the table's base and arm column headings


def fmt_s(x: float | None, fmt: str = ".1f") -> str:
    return "—" if x is None else format(x, fmt)


def fmt_ci(ci: list[float | None]) -> str:
    return f"[{fmt_s(ci[0])}, {fmt_s(ci[1])}]"


def verdict(d: dict[str, Any]) -> str:
    lo, hi = d["ci_s"]
    if lo is None or hi is None:
        return "no interval"
    if hi < 0:
        return "faster, the interval below 0"
    if lo > 0:
        return "slower, the interval above 0"
    return "not distinguishable (the interval includes 0)"


def comparison_rows(m: dict[str, Any], arm: Arm) -> list[Row]:
    """The out-of-fold AUC and the paired Eq. 1 differences (training, verification)."""
    name, train, ver = m["model"], m["training"], m["verification"]
    diff = f"{arm.key}_minus_base"
    d_train, d_ver = train[diff]["eq1"], ver[diff]["eq1"]
    return [
        Row(
            f"{arm.prefix}_oof_window_auc",
            f"out-of-fold window AUC of {name} {arm.trained}",
            None,
            m["oof"][arm.key]["window_auc"],
            "1",
            f"{arm.without} {fmt_s(m['oof']['base']['window_auc'], '.3f')}; the same "
            f"{train['attempts']} training attempts scored out of fold",
        ),
        Row(
            f"{arm.prefix}_vs_base_oof_eq1_s",
            f"Eq. 1 (paper's rule) {arm.difference}, {name} out of fold",
            None,
            d_train["value_s"],
            "s",
            f"paired over a bootstrap of the {train['attempts']} training attempts, 95 % "
            f"{fmt_ci(d_train['ci_s'])} s: {verdict(d_train)}",
        ),
        Row(
            f"{arm.prefix}_vs_base_eq1_s",
            f"Eq. 1 (paper's rule) {arm.difference}, {name}'s fold ensemble, reactive verification",
            None,
            d_ver["value_s"],
            "s",
            f"paired over the episode bootstrap, 95 % {fmt_ci(d_ver['ci_s'])} s: "
            f"{verdict(d_ver)}; replay {fmt_s(ver[diff]['replay']['value_s'])} s "
            f"{fmt_ci(ver[diff]['replay']['ci_s'])}",
        ),
    ]


def comparison_table(m: dict[str, Any], arm: Arm) -> list[str]:
    """Eq. 1 of base and arm and their paired difference, training and verification."""
    base, other = arm.columns
    lines = [
        f"| attempts | n | Eq. 1 {base} (s) | Eq. 1 {other} (s) | {other} − {base} (s) | 95 % |",
        "|---|---|---|---|---|---|",
    ]
    for part in ("training", "verification"):
        p = m[part]
        d = p[f"{arm.key}_minus_base"]["eq1"]
        lines.append(
            f"| {part} | {p['attempts']} | {fmt_s(p['base']['eq1']['value_s'])} "
            f"{fmt_ci(p['base']['eq1']['ci_s'])} | {fmt_s(p[arm.key]['eq1']['value_s'])} "
            f"{fmt_ci(p[arm.key]['eq1']['ci_s'])} | {fmt_s(d['value_s'])} | {fmt_ci(d['ci_s'])} |"
        )
    return lines


def comparison_section(m: dict[str, Any], arm: Arm, title: str, intro: str) -> Section:
    """`intro`, the shared method sentence, then `comparison_table`."""
    lines = [
        f"{intro} The paper's rule throughout (nothing chosen), differences paired.",
        "",
        *comparison_table(m, arm),
    ]
    return Section(title, "\n".join(lines))
