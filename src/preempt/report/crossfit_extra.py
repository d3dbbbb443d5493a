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

from preempt.report.rows import Fragment, Row, Section

#: the metrics key this section reads (not `crossfit_*`: those are the zoo's cross-fits)
KEY = "extra_data"


def _s(x: float | None, fmt: str = ".1f") -> str:
    return "—" if x is None else format(x, fmt)


def _ci(ci: list[float | None]) -> str:
    return f"[{_s(ci[0])}, {_s(ci[1])}]"


def _verdict(d: dict[str, Any]) -> str:
    lo, hi = d["ci_s"]
    if lo is None or hi is None:
        return "no interval"
    if hi < 0:
        return "faster, the interval below 0"
    if lo > 0:
        return "slower, the interval above 0"
    return "not distinguishable (the interval includes 0)"


def _bias(m: dict[str, Any]) -> str:
    e = m["extra"]
    return (
        f"{e['attempts']} attempts of the {e['experiment']} experiment that its recorded "
        f"detector did not preempt ({e['successes']} successes, {e['failures']} failures): "
        "its caught failures are missing, so the extra failures are those that looked "
        "like successes to it"
    )


def _rows(m: dict[str, Any]) -> list[Row]:
    name, train, ver = m["model"], m["training"], m["verification"]
    d_train, d_ver = train["extra_minus_base"]["eq1"], ver["extra_minus_base"]["eq1"]
    return [
        Row(
            "extra_data_attempts",
            f"extra training attempts in every fold of {name}'s cross-fit",
            None,
            m["extra"]["attempts"],
            "count",
            _bias(m),
        ),
        Row(
            "extra_data_oof_window_auc",
            f"out-of-fold window AUC of {name} trained with the extra attempts",
            None,
            m["oof"]["extra"]["window_auc"],
            "1",
            f"without them {_s(m['oof']['base']['window_auc'], '.3f')}; the same "
            f"{train['attempts']} training attempts scored out of fold",
        ),
        Row(
            "extra_data_vs_base_oof_eq1_s",
            f"Eq. 1 (paper's rule) with minus without the extra attempts, {name} out of fold",
            None,
            d_train["value_s"],
            "s",
            f"paired over a bootstrap of the {train['attempts']} training attempts, 95 % "
            f"{_ci(d_train['ci_s'])} s: {_verdict(d_train)}",
        ),
        Row(
            "extra_data_vs_base_eq1_s",
            f"Eq. 1 (paper's rule) with minus without the extra attempts, {name}'s fold "
            "ensemble, reactive verification",
            None,
            d_ver["value_s"],
            "s",
            f"paired over the episode bootstrap, 95 % {_ci(d_ver['ci_s'])} s: "
            f"{_verdict(d_ver)}; replay {_s(ver['extra_minus_base']['replay']['value_s'])} s "
            f"{_ci(ver['extra_minus_base']['replay']['ci_s'])}",
        ),
    ]


def _folds(m: dict[str, Any]) -> str:
    """The fold fits' wall-time span (a fold sharing the cores shows as the slow end)."""
    fits = m["wall_s"].get("folds_fit") or []
    return f"fold fits {min(fits):.0f}–{max(fits):.0f} s" if fits else "no fold times"


def _section(m: dict[str, Any]) -> Section:
    lines = [
        f"Extra training data for {m['model']} (issue 17's ablation): {_bias(m)}. They join "
        f"every fold's training of the {m['folds']}-fold cross-fit and are never held out, "
        "so both cross-fits score the same training attempts out of fold; their fold "
        "ensembles are judged on the same verification attempts. The paper's rule "
        "throughout (nothing chosen), differences paired. "
        f"{m['wall_s']['total'] / 60:.0f} min in all here ({_folds(m)}).",
        "",
        "| attempts | n | Eq. 1 without (s) | Eq. 1 with (s) | with − without (s) | 95 % |",
        "|---|---|---|---|---|---|",
    ]
    for part in ("training", "verification"):
        p = m[part]
        d = p["extra_minus_base"]["eq1"]
        lines.append(
            f"| {part} | {p['attempts']} | {_s(p['base']['eq1']['value_s'])} "
            f"{_ci(p['base']['eq1']['ci_s'])} | {_s(p['extra']['eq1']['value_s'])} "
            f"{_ci(p['extra']['eq1']['ci_s'])} | {_s(d['value_s'])} | {_ci(d['ci_s'])} |"
        )
    return Section(f"Extra training data (stage crossfit_extra@{m['model']})", "\n".join(lines))


def fragment(metrics: dict[str, Any], params: dict[str, Any]) -> Fragment:
    """The four rows and the section (`params` is not read)."""
    m = metrics[KEY]
    return Fragment(rows=_rows(m), sections=[_section(m)])
