"""Predicted preemptive makespan against the decision threshold (stage fig_threshold).

Inputs (`--input KEY=PATH`, all required):
- `curves`: metrics/zoo_curves.json (stage zoo): per model, Eq. 1's predicted makespan
  (derived chain, unit step) against the threshold on the reactive verification set
  (from contact, the paper's start) and the cross-validated curve on the training
  experiment, plus each model's paper-rule and CV-chosen points;
- `zoo`: metrics/zoo.json (stage zoo): the same points' 95 % bootstrap intervals over
  episodes (`verification_intervals`, the replicates of `results.md`), the zoo's choice
  with its interval, and its paired difference to the paper's FCN at θ 0.90;
- `stats`: metrics/experiment_stats.json: the authors' detector, measured in the
  preemptive experiment (mean and its bootstrap interval);
- `detect`: metrics/detect.json `bounds`: the reactive bound (no predictor) above and the
  oracle (always right, at the first window) below; the unit-step forms are drawn where
  present, like for like with the unit-step curves.

A: the reference model (zoo.reference, the paper's FCN): verification and CV curves, the
bounds, the authors' measured detector, its points at θ 0.90 and at the CV-chosen rule.
B: every zoo model's verification curve with its CV-chosen threshold; a curve above the
common y range is marked on the top edge and named. C: every model's predicted makespan
at θ 0.90 and at its CV-chosen rule, and the zoo's choice, each with its interval. The
verification curve of the reference model (A) and of the zoo's chosen detector (B; a
cross-fitted choice is drawn there as a line of its own) carry a light band: the
per-threshold percentile interval of Eq. 1 over the zoo's episode-bootstrap replicates
(`verification_offset0_band_s` of zoo_curves.json, the draws of the points' intervals;
its confidence named from the data). A zoo_curves.json without the band is refused
(rerun stage zoo). Thresholds where Eq. 1 is undefined (every success aborted) are gaps;
a band whose upper bound is infinite runs off the top edge.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from preempt import config
from preempt.figures.style import (
    OKABE_ITO,
    FigureInputError,
    Style,
    read_json,
    require_inputs,
    save_figure,
)
from preempt.figures.uncertainty import INTERVAL_WORDS
from preempt.vocabulary import decision_period_name, model_name, policy_name, rule_name

#: zoo model colours and dashes (panels B and C), in zoo order; the paper FCN is "ours";
#: orange, blue and green are left to the reactive, preemptive and oracle lines
ZOO_LINES = (
    ("reddish_purple", "-"),
    ("vermillion", "-"),
    ("sky_blue", "-"),
    ("black", "--"),
    ("yellow", "-"),
    ("black", ":"),
)
#: marker per rule: the paper's θ 0.90 hollow circle, the CV-chosen rule a diamond
RULE_MARKERS = {"paper_rule": "o", "cv_rule": "D"}


@dataclass(frozen=True)
class Point:
    """One model's predicted makespan at one rule, with its bootstrap interval."""

    label: str
    value_s: float
    low_s: float
    high_s: float
    colour: str
    marker: str


def _mark(
    ax: Any, x: float | None, y: float | None, marker: str, colour: str, label: str | None = None
) -> None:
    """One point: hollow (white inside, so a line under it does not show through), filled
    for the measured detector (square) and the zoo's choice (star)."""
    filled = marker in ("*", "s")
    ax.scatter(
        [] if x is None else [x],
        [] if y is None else [y],
        marker=marker,
        s=40 if marker == "*" else 22,
        facecolor=colour if filled else "white",
        edgecolor=colour,
        linewidths=1.2,
        zorder=5,
        label=label,
    )


def _bounds(detect: dict[str, Any]) -> dict[str, tuple[float, str]]:
    """{'reactive': (s, label), 'oracle': (s, label)} from detect.json's bounds."""
    out: dict[str, tuple[float, str]] = {}
    b = detect.get("bounds") or {}
    for key in ("reactive", "oracle"):
        for name, form in ((f"{key}_step1_s", "1 s step"), (f"{key}_s", "continuous")):
            if isinstance(b.get(name), int | float):
                out[key] = (float(b[name]), form)
                break
    return out


def _y(values: list[float | None]) -> np.ndarray:
    return np.array([np.nan if v is None else v for v in values], dtype=float)


#: the band's fill: the curve's colour, this light, no edge, under the lines
BAND_ALPHA = 0.2
#: where a band's upper bound is infinite (None in the JSON) the fill runs up to this,
#: far above any y range (the limits are set explicitly, so it never scales an axis)
BAND_OPEN_TOP_S = 1e9


@dataclass(frozen=True)
class Band:
    """A verification curve's per-threshold bootstrap band."""

    low_s: np.ndarray
    high_s: np.ndarray
    confidence: float

    def words(self) -> str:
        return f"{100 * self.confidence:g} % episode bootstrap"


def band(entry: dict[str, Any], key: str) -> Band:
    """The band of `entry`'s verification curve (offset 0), or FigureInputError."""
    b = (entry.get("curves") or {}).get("verification_offset0_band_s")
    if not isinstance(b, dict) or not {"lo", "hi", "confidence"} <= set(b):
        raise FigureInputError(
            f"zoo_curves.json lacks models.{key}.curves.verification_offset0_band_s; "
            "rerun stage zoo"
        )
    low, high = _y(b["lo"]), _y(b["hi"])
    high = np.where(np.isnan(high) & np.isfinite(low), BAND_OPEN_TOP_S, high)
    return Band(low, high, float(b["confidence"]))


def _fill(ax: Any, x: np.ndarray, b: Band, colour: str, label: str) -> None:
    ax.fill_between(
        x, b.low_s, b.high_s, color=colour, alpha=BAND_ALPHA, linewidth=0, zorder=1, label=label
    )


def single_models(models: dict[str, Any]) -> dict[str, Any]:
    """The zoo_train models of the curves, without their cross-fitted NAME@DEPLOYED
    entries: one line per model keeps panel B readable (the cross-fits are rows of the
    zoo's table; the chosen one is in panel C)."""
    return {k: v for k, v in models.items() if "@" not in k}


def _colour(k: int) -> tuple[str, str]:
    colour_name, dash = ZOO_LINES[k % len(ZOO_LINES)]
    return OKABE_ITO[colour_name], dash


def points(curves: dict[str, Any], zoo: dict[str, Any], sample_period_s: float) -> list[Point]:
    """Panel C's rows: each single model at θ 0.90 and at its CV rule, then the zoo's
    choice; the intervals from zoo.json, whose values must be the curves' points."""
    out: list[Point] = []
    summaries = zoo.get("models") or {}
    for k, (key, entry) in enumerate(single_models(curves.get("models") or {}).items()):
        colour, _ = _colour(k)
        for rule, marker in RULE_MARKERS.items():
            drawn = entry[rule]
            if drawn.get("verification_s") is None:
                continue
            try:
                eq1 = summaries[key][rule]["verification_intervals"]["eq1"]
            except (KeyError, TypeError) as err:
                raise FigureInputError(
                    f"zoo.json lacks models.{key}.{rule}.verification_intervals; rerun stage zoo"
                ) from err
            if not np.isclose(eq1["value_s"], drawn["verification_s"], rtol=1e-9):
                raise FigureInputError(
                    f"zoo.json and zoo_curves.json disagree on {key} {rule} "
                    f"({eq1['value_s']} vs {drawn['verification_s']}); rerun stage zoo"
                )
            words = rule_name(
                drawn["threshold"], int(drawn.get("start_offset_samples", 0)), sample_period_s
            )
            prefix = "" if rule == "paper_rule" else "CV-chosen "
            lo, hi = eq1["ci_s"]
            out.append(
                Point(f"{model_name(key)}, {prefix}{words}", eq1["value_s"], lo, hi, colour, marker)
            )
    best = zoo.get("best") or {}
    if best.get("verification_eq1_s") is not None:
        rule = _best_rule(zoo, best, sample_period_s)
        out.append(
            Point(
                f"the zoo's choice: {model_name(best['model'])},{rule}",
                best["verification_eq1_s"],
                best["verification_eq1_ci_low_s"],
                best["verification_eq1_ci_high_s"],
                OKABE_ITO["black"],
                "*",
            )
        )
    return out


def _best_rule(zoo: dict[str, Any], best: dict[str, Any], sample_period_s: float) -> str:
    """The zoo's chosen rule in words, after a space: a threshold rule, or on a line of its
    own (a policy's name is long) the fitted policy it names."""
    if best.get("threshold") is not None:
        offset = int(best.get("start_offset_samples", 0))
        return " " + rule_name(best["threshold"], offset, sample_period_s)
    policies = ((zoo.get("models") or {}).get(best["model"]) or {}).get("policies") or {}
    record = policies.get(best.get("rule"))
    if not isinstance(record, dict):
        raise FigureInputError(
            f"zoo.json: best rule {best.get('rule')!r} is not a policy of {best['model']}; "
            "rerun stage zoo"
        )
    return "\n" + policy_name(record)


def _paired_text(zoo: dict[str, Any]) -> str | None:
    """The zoo's choice against the paper's FCN at θ 0.90, paired over the replicates."""
    d = (zoo.get("best_vs_paper_rule") or {}).get("eq1")
    if not d:
        return None
    lo, hi = d["ci_s"]
    return (
        f"the zoo's choice − paper's FCN at θ 0.90: {d['value_s']:+.1f} s "
        f"(paired 95 % interval {lo:+.1f} to {hi:+.1f} s)"
    )


def _reference_panel(
    ax: Any,
    m: dict[str, Any],
    bounds: dict[str, tuple[float, str]],
    authors: tuple[float, float, float] | None,
    style: Style,
    sample_period_s: float,
) -> list[float]:
    """Panel A; returns the values its y range must hold."""
    ours = style.policy("ours")
    c = m["curves"]
    thr = np.asarray(c["thresholds"], dtype=float)
    verification = _y(c["verification_offset0_s"])
    b = band(m, "reference")
    ax.plot(thr, verification, color=ours, lw=1.4, label="verification set")
    _fill(ax, thr, b, ours, f"verification set, {b.words()}")
    ax.plot(
        thr,
        _y(c["training_cv_s"]),
        color=ours,
        lw=1.1,
        ls="--",
        label="training set (cross-validated)",
    )
    top = list(verification)
    for key in ("reactive", "oracle"):
        if key in bounds:
            v, form = bounds[key]
            ax.axhline(v, color=style.policy(key), lw=1.0, label=f"{key} bound ({form})")
            top.append(v)
    if authors is not None:
        ax.axhline(
            authors[0],
            color=style.policy("preemptive"),
            lw=1.0,
            ls=":",
            label="authors' detector, measured",
        )
        top.append(authors[0])
    for rule, marker in RULE_MARKERS.items():
        p = m[rule]
        if p.get("verification_s") is None:
            continue
        words = rule_name(p["threshold"], int(p.get("start_offset_samples", 0)), sample_period_s)
        label = f"at {words}" if rule == "paper_rule" else f"at its CV-chosen {words}"
        _mark(ax, p["threshold"], p["verification_s"], marker, ours, label)
    ax.set_xlabel("decision threshold θ (probability)")
    ax.set_ylabel("predicted preemptive makespan (s)")
    ax.set_title("A  paper's FCN: Eq. 1 against θ", loc="left")
    return top


def _models_panel(
    bx: Any,
    models: dict[str, Any],
    chosen: str | None,
    bounds: dict[str, tuple[float, str]],
    style: Style,
    sample_period_s: float,
) -> list[tuple[str, np.ndarray, np.ndarray, str]]:
    """Panel B, the band behind the zoo's chosen detector's curve (`chosen`: its entry,
    drawn as a line of its own when it is a cross-fitted one); returns each model's curve
    for the off-scale note."""
    curves = []
    for k, (key, entry) in enumerate(single_models(models).items()):
        colour, dash = _colour(k)
        cc = entry["curves"]
        x = np.asarray(cc["thresholds"], dtype=float)
        yv = _y(cc["verification_offset0_s"])
        period = decision_period_name(int(entry.get("decision_period", 1)), sample_period_s)
        bx.plot(x, yv, color=colour, lw=1.2, ls=dash, label=f"{model_name(key)} ({period})")
        if key == chosen:
            b = band(entry, key)
            _fill(bx, x, b, colour, f"the zoo's choice ({b.words()})")
        curves.append((model_name(key), x, yv, colour))
        sel = entry["cv_rule"]
        if sel.get("verification_s") is not None:
            _mark(bx, sel["threshold"], sel["verification_s"], "D", colour)
    if chosen is not None and chosen not in single_models(models):
        entry, colour = models[chosen], OKABE_ITO["black"]
        x = np.asarray(entry["curves"]["thresholds"], dtype=float)
        yv = _y(entry["curves"]["verification_offset0_s"])
        b = band(entry, chosen)
        bx.plot(x, yv, color=colour, lw=1.0)
        _fill(bx, x, b, colour, f"the zoo's choice: {model_name(chosen)}\n({b.words()})")
        curves.append((model_name(chosen), x, yv, colour))
    for key in ("reactive", "oracle"):
        if key in bounds:
            bx.axhline(bounds[key][0], color=style.policy(key), lw=1.0)
    _mark(bx, None, None, "D", "0.3", "its CV-chosen θ")
    bx.set_xlabel("decision threshold θ (probability)")
    bx.set_title("B  every model, reactive verification set", loc="left")
    return curves


def _points_panel(
    cx: Any,
    rows: list[Point],
    bounds: dict[str, tuple[float, str]],
    authors: tuple[float, float, float] | None,
    style: Style,
    note: str | None,
) -> None:
    """Panel C: every point with its interval, the measured detector and the bounds."""
    entries = [*rows]
    if authors is not None:
        v, lo, hi = authors
        entries.append(
            Point(
                "authors' detector, measured preemptive mean",
                v,
                lo,
                hi,
                style.policy("preemptive"),
                "s",
            )
        )
    y = np.arange(len(entries))[::-1]
    for yi, p in zip(y, entries, strict=True):
        cx.errorbar(
            p.value_s,
            yi,
            xerr=[[p.value_s - p.low_s], [p.high_s - p.value_s]],
            fmt="none",
            ecolor=p.colour,
            lw=1.1,
            capsize=2,
        )
        _mark(cx, p.value_s, yi, p.marker, p.colour)
    for key in ("reactive", "oracle"):
        if key in bounds:
            cx.axvline(bounds[key][0], color=style.policy(key), lw=1.0)
            cx.text(
                bounds[key][0],
                len(entries) - 0.1,
                f" {key} bound",
                color=style.policy(key),
                ha="left",
                va="center",
                fontsize=style.small_font,
            )
    cx.set_yticks(y, [p.label for p in entries], fontsize=style.small_font)
    cx.set_ylim(-0.7, len(entries) + 0.3)  # the top row names the bounds
    cx.set_xlabel(
        f"predicted preemptive makespan (s); bars: {INTERVAL_WORDS['episodes']}"
        + (f"\n{note}" if note else ""),
        loc="right",
    )
    cx.set_title("C  every model at θ 0.90 and at its CV-chosen rule", loc="left")


def _legend_below(ax: Any, key: Any) -> None:
    """`ax`'s legend, in the empty axes `key` under it."""
    key.axis("off")
    key.legend(*ax.get_legend_handles_labels(), loc="upper left", frameon=False, borderaxespad=0.0)


def make(
    curves: dict[str, Any],
    zoo: dict[str, Any],
    authors: tuple[float, float, float] | None,
    bounds: dict[str, tuple[float, str]],
    out: Path,
    style: Style,
    sample_period_s: float,
) -> dict[str, Path]:
    """Three panels at double-column width; A and B share one y range no point leaves."""
    models = curves.get("models") or {}
    fcn = curves.get("reference")
    if fcn not in models:
        raise FigureInputError(
            f"zoo_curves.json has no curves of its reference model {fcn!r}; run stage zoo"
        )
    rows = points(curves, zoo, sample_period_s)
    top_in, c_in = 3.4, 0.19 * (len(rows) + 2) + 0.75
    fig = style.print_canvas("double", top_in + c_in)
    upper, lower = fig.subfigures(2, 1, height_ratios=[top_in, c_in])
    grid = upper.add_gridspec(2, 2, height_ratios=[2.35, 1.05])
    ax, bx = upper.add_subplot(grid[0, 0]), upper.add_subplot(grid[0, 1])
    ax_key, bx_key = upper.add_subplot(grid[1, 0]), upper.add_subplot(grid[1, 1])
    cx = lower.add_subplot()
    bx.sharey(ax)
    bx.tick_params(labelleft=False)
    top = _reference_panel(ax, models[fcn], bounds, authors, style, sample_period_s)
    _legend_below(ax, ax_key)
    chosen = (zoo.get("best") or {}).get("model")
    if chosen is not None and chosen not in models:
        raise FigureInputError(
            f"zoo_curves.json has no curves of the zoo's choice {chosen!r}; rerun stage zoo"
        )
    off_scale = _models_panel(bx, models, chosen, bounds, style, sample_period_s)
    _legend_below(bx, bx_key)
    finite = [v for v in top if np.isfinite(v)]
    y_top = 1.15 * max(finite) if finite else 200.0
    ax.set_ylim(0, y_top)
    _name_off_scale(bx, off_scale, y_top)
    thr = np.asarray(models[fcn]["curves"]["thresholds"], dtype=float)
    for a in (ax, bx):
        a.set_xlim(float(thr.min()) - 0.01, 1.005)
    _points_panel(cx, rows, bounds, authors, style, _paired_text(zoo))
    return save_figure(fig, out, style)


def _name_off_scale(
    ax: Any, curves: list[tuple[str, np.ndarray, np.ndarray, str]], y_top: float
) -> None:
    """Mark where a curve leaves the y range (triangles on the top edge) and say how far."""
    lines = []
    for name, x, y, colour in curves:
        above = np.isfinite(y) & (y > y_top)
        if not above.any():
            continue
        peak = int(np.nanargmax(np.where(above, y, np.nan)))
        lo, hi = float(x[above].min()), float(x[above].max())
        ax.scatter(
            x[above],
            np.full(int(above.sum()), y_top),
            marker="^",
            s=12,
            color=colour,
            clip_on=False,
            zorder=6,
        )
        lines.append(
            (
                f"▲ {name} above {y_top:.0f} s for θ {lo:.2f}–{hi:.2f}\n"
                f"   (peak {y[peak]:.0f} s at θ {x[peak]:.2f})",
                colour,
            )
        )
    for k, (text, colour) in enumerate(lines):
        ax.text(
            0.03,
            0.04 + 0.14 * k,
            text,
            transform=ax.transAxes,
            color=colour,
            va="bottom",
            ha="left",
        )


def _authors(stats: dict[str, Any]) -> tuple[float, float, float] | None:
    """The measured preemptive mean makespan and its bootstrap interval, if stated."""
    p = stats.get("preemptive") or {}
    if p.get("makespan_mean_s") is None or not p.get("makespan_mean_ci_s"):
        return None
    lo, hi = p["makespan_mean_ci_s"]
    return float(p["makespan_mean_s"]), float(lo), float(hi)


def draw(
    name: str, inputs: Mapping[str, Path], out: Path, style: Style, params: Mapping[str, Any]
) -> dict[str, Path]:
    """`preempt figure fig_threshold --input curves=metrics/zoo_curves.json
    --input zoo=metrics/zoo.json --input stats=metrics/experiment_stats.json
    --input detect=metrics/detect.json`."""
    require_inputs(name, inputs, "curves", "zoo", "stats", "detect")
    period = float(config.section(dict(params), "data", "sample_period_s"))
    return make(
        read_json(inputs["curves"], "the zoo's curves"),
        read_json(inputs["zoo"], "the zoo's summary"),
        _authors(read_json(inputs["stats"], "experiment statistics")),
        _bounds(read_json(inputs["detect"], "detect metrics")),
        Path(out),
        style,
        period,
    )
