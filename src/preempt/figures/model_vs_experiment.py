"""Model against experiment: every predicted makespan beside the measured one it predicts.

Reads the detect stage's `metrics/detect.json` (input key `detect`): its
`model_vs_experiment` block (each prediction with a bootstrap interval over resampled
episodes, and experiment_stats' measured means with their intervals) and `bounds`.
Three groups of rows, each against its measured makespan with the paper's ±3 % band:

- reactive policy: Eq. 9 as printed, derived (1 s step) and continuous, against the
  measured reactive makespan (Twist-Reactive-Verification);
- the authors' detector: Eq. 1 with its statistics reconstructed from
  Twist-Preemptive-Verification (printed, derived, continuous; and with the reactive
  MTS / MTF), against the measured preemptive makespan;
- our detector at the paper's rule: Eq. 1 from our confusion matrix on the reactive
  attempts (printed, derived, continuous) and the counterfactual replay (structure-
  preserving and fully resampled), against the same measured preemptive makespan (the
  paper's comparison; the authors' detector, not ours, produced that measurement);

and the oracle bound. Colours: reactive orange, preemptive (authors) blue, ours reddish
purple, oracle green (`Style.policy`); the marker says the form.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from preempt.figures.style import FigureInputError, Style, read_json, save_figure

#: the paper's claim: Eq. 1 predicts the measured makespans within 3 %
CLAIM_PCT = 3.0
MARKERS = {
    "measured": "s",
    "printed": "v",
    "derived": "o",
    "continuous": "D",
    "replay": "*",
    "bound": "P",
}
FORM_LABELS = {
    "measured": "measured (episode bootstrap CI)",
    "printed": "as printed",
    "derived": "derived, 1 s step",
    "continuous": "derived, continuous time",
    "replay": "counterfactual replay",
    "bound": "bound",
}


@dataclass(frozen=True)
class Entry:
    """One row of the figure: a makespan (s) with its interval, in a group."""

    group: str
    label: str
    value: float
    ci: tuple[float, float] | None
    form: str
    colour: str  # a policy of `Style.policy`


@dataclass(frozen=True)
class Group:
    """Rows compared with one measured makespan (None: no band)."""

    title: str
    measured: float | None
    colour: str
    entries: tuple[Entry, ...]


def _ci(block: Mapping[str, Any] | None) -> tuple[float, float] | None:
    ci = (block or {}).get("ci_s")
    if not ci or ci[0] is None or ci[1] is None:
        return None
    return float(ci[0]), float(ci[1])


def _pred(
    group: str, label: str, block: Mapping[str, Any] | None, form: str, colour: str
) -> list[Entry]:
    if not block or block.get("value") is None:
        return []
    return [Entry(group, label, float(block["value"]), _ci(block), form, colour)]


def groups(detect: Mapping[str, Any]) -> list[Group]:
    """The figure's rows from a detect.json (raises if it has no comparison block)."""
    mve = detect.get("model_vs_experiment")
    if not isinstance(mve, Mapping):
        raise FigureInputError(
            "detect JSON has no model_vs_experiment block: rerun `dvc repro detect` "
            "(it needs a trained model)"
        )
    meas = mve.get("measured") or {}
    react_m = meas.get("reactive_s", mve.get("measured_reactive_from_attempts_s"))
    pre_m = meas.get("preemptive_s")

    def measured(group: str, label: str, key: str, colour: str) -> list[Entry]:
        if meas.get(f"{key}_s") is None:
            return []
        ci = meas.get(f"{key}_ci_s")
        interval = (float(ci[0]), float(ci[1])) if ci else None
        return [Entry(group, label, float(meas[f"{key}_s"]), interval, "measured", colour)]

    g1 = "Reactive policy (no predictor): Eq. 9"
    eq9 = mve["eq9"]
    reactive = [
        *measured(g1, "measured, Twist-Reactive-Verification", "reactive", "reactive"),
        *_pred(g1, "Eq. 9 as printed", eq9.get("printed_s"), "printed", "reactive"),
        *_pred(g1, "Eq. 9 derived (1 s step)", eq9.get("derived_step1_s"), "derived", "reactive"),
        *_pred(g1, "Eq. 9 continuous", eq9.get("derived_step0_s"), "continuous", "reactive"),
    ]
    g2 = "Preemptive, the authors' detector: Eq. 1 with its reconstructed statistics"
    au = mve.get("eq1_authors") or {}
    au_ci = au.get("ci_s") or {}

    def authors(label: str, key: str, form: str) -> list[Entry]:
        if au.get(key) is None:
            return []
        return _pred(g2, label, {"value": au[key], "ci_s": au_ci.get(key)}, form, "preemptive")

    transfer = au.get("with_reactive_mts_mtf") or {}
    authors_rows = [
        *measured(g2, "measured, Twist-Preemptive-Verification", "preemptive", "preemptive"),
        *authors("Eq. 1 as printed", "printed_s", "printed"),
        *authors("Eq. 1 derived (1 s step)", "derived_step1_s", "derived"),
        *authors("Eq. 1 continuous", "derived_step0_s", "continuous"),
        *_pred(
            g2,
            "Eq. 1 derived, reactive MTS/MTF",
            transfer.get("derived_step1_s"),
            "derived",
            "preemptive",
        ),
    ]
    g3 = "Our detector at the paper's rule on the reactive attempts, vs measured preemptive"
    eq1 = mve["eq1_ours"]
    rep = mve["replay"]
    ours = [
        *_pred(g3, "Eq. 1 as printed", eq1.get("printed_s"), "printed", "ours"),
        *_pred(g3, "Eq. 1 derived (1 s step)", eq1.get("derived_step1_s"), "derived", "ours"),
        *_pred(g3, "Eq. 1 continuous", eq1.get("derived_step0_s"), "continuous", "ours"),
    ]
    for method, label in (("structure", "replay, real episodes"), ("resampled", "replay, iid")):
        r = rep.get(method)
        if r:
            ours += _pred(
                g3, label, {"value": r["expected_s"], "ci_s": r["ci_s"]}, "replay", "ours"
            )
    g4 = "Lower bound"
    oracle = _pred(g4, "oracle (right at the first window)", mve.get("oracle"), "bound", "oracle")
    out = [
        Group(g1, react_m, "reactive", tuple(reactive)),
        Group(g2, pre_m, "preemptive", tuple(authors_rows)),
        Group(g3, pre_m, "preemptive", tuple(ours)),
        Group(g4, None, "oracle", tuple(oracle)),
    ]
    return [g for g in out if g.entries]


def make(detect: Mapping[str, Any], out: Path, style: Style) -> dict[str, Path]:
    """Draw the dot-and-interval chart of every prediction against its measurement."""
    gs = groups(detect)
    rows = sum(len(g.entries) for g in gs) + len(gs)
    fig, ax = style.figure(figsize=(8.6, 0.34 * rows + 1.6))
    y = 0.0
    ticks: list[float] = []
    labels: list[str] = []
    for g in gs:
        top = y
        ax.text(
            0.0,
            y,
            g.title,
            transform=ax.get_yaxis_transform(),
            ha="left",
            va="center",
            fontweight="bold",
            fontsize=style.font_size - 0.5,
        )
        y += 1.0
        first = y
        for e in g.entries:
            colour = style.policy(e.colour)
            if e.ci is not None:
                ax.plot(e.ci, (y, y), color=colour, lw=1.6, solid_capstyle="butt")
            filled = e.form in ("measured", "derived", "replay", "bound")
            ax.plot(
                e.value,
                y,
                marker=MARKERS[e.form],
                ms=11 if e.form == "replay" else 7,
                color=colour,
                mfc=colour if filled else "white",
                mew=1.4,
                ls="none",
                zorder=3,
            )
            ci = "" if e.ci is None else f" [{e.ci[0]:.1f}, {e.ci[1]:.1f}]"
            ticks.append(y)
            labels.append(f"{e.label}: {e.value:.1f} s{ci}")
            y += 1.0
        if g.measured is not None:
            lo, hi = g.measured * (1 - CLAIM_PCT / 100), g.measured * (1 + CLAIM_PCT / 100)
            ax.fill_betweenx(
                (first - 0.5, y - 0.5),
                lo,
                hi,
                color=style.policy(g.colour),
                alpha=0.15,
                lw=0,
                zorder=1,
            )
            ax.plot(
                (g.measured, g.measured),
                (top + 0.5, y - 0.5),
                color=style.policy(g.colour),
                lw=0.8,
                ls=":",
                zorder=2,
            )
    ax.set_yticks(ticks, labels)
    ax.set_ylim(y - 0.4, -0.6)
    ax.set_xlabel("expected makespan per episode (s)")
    ax.grid(axis="y", visible=False)
    handles = [
        Line2D(
            [],
            [],
            marker=MARKERS[f],
            ls="none",
            color="#555555",
            mfc="#555555" if f in ("measured", "derived", "replay", "bound") else "white",
            ms=11 if f == "replay" else 7,
            label=FORM_LABELS[f],
        )
        for f in MARKERS
    ]
    handles.append(Patch(color="#555555", alpha=0.2, label=f"measured ± {CLAIM_PCT:g} % (paper)"))
    conf = float((detect["model_vs_experiment"].get("bootstrap") or {}).get("confidence", 0.95))
    handles.append(
        Line2D([], [], color="#555555", lw=1.6, label=f"{100 * conf:.0f} % bootstrap interval")
    )
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    ax.set_title("Predicted against measured makespans")
    return save_figure(fig, out, style)


def draw(
    name: str, inputs: Mapping[str, Path], out: Path, style: Style, params: Mapping[str, Any]
) -> dict[str, Path]:
    """`preempt figure fig_model_vs_experiment --input detect=metrics/detect.json`."""
    del name, params
    if "detect" not in inputs:
        raise FigureInputError("fig_model_vs_experiment needs --input detect=metrics/detect.json")
    return make(read_json(inputs["detect"], "the detect metrics"), Path(out), style)
