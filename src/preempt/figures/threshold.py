"""Predicted preemptive makespan against the decision threshold (stage fig_threshold).

Inputs (`--input KEY=PATH`):
- `curves` (required): metrics/zoo_curves.json (stage zoo): per model, Eq. 1's predicted
  makespan (derived chain, unit step) against the threshold on the reactive verification
  set (start offset 0, the paper's start) and the cross-validated curve on the training
  experiment's validation split, plus each model's paper-rule and CV-selected points;
- `stats` (optional): metrics/experiment_stats.json: the authors' detector, measured in
  the preemptive experiment (`preemptive.makespan_mean_s`, 83.4 s);
- `detect` (optional): metrics/detect.json `bounds`: the reactive bound (no predictor)
  above and the oracle (always right, at the first window) below; the unit-step forms
  (`reactive_step1_s`, `oracle_step1_s`) are drawn where present, like for like with the
  unit-step curves, else `reactive_s` / `oracle_s`. Without the file the bounds are
  left out (and the legend says so).

Left: the reference model (zoo.reference, the paper's FCN): verification curve, CV curve, and
the points: the authors' detector, ours at 0.90, ours with the CV-optimised rule, the
best of the zoo. Right: every zoo model's verification curve, with its CV-selected
threshold marked. Thresholds where Eq. 1 is undefined (every success aborted) are gaps.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from preempt.figures.style import OKABE_ITO, FigureInputError, Style, read_json, save_figure

#: zoo model colours and dashes (right panel), in zoo order; the paper FCN is "ours";
#: orange, blue and green are left to the reactive, preemptive and oracle lines
ZOO_LINES = (
    ("reddish_purple", "-"),
    ("vermillion", "-"),
    ("sky_blue", "-"),
    ("black", "--"),
    ("yellow", "-"),
    ("black", ":"),
)


def _bounds(detect: dict[str, Any] | None) -> dict[str, tuple[float, str]]:
    """{'reactive': (s, label), 'oracle': (s, label)} from detect.json's bounds, if any."""
    out: dict[str, tuple[float, str]] = {}
    b = (detect or {}).get("bounds") or {}
    for key in ("reactive", "oracle"):
        for name, form in ((f"{key}_step1_s", "1 s step"), (f"{key}_s", "continuous")):
            if isinstance(b.get(name), int | float):
                out[key] = (float(b[name]), form)
                break
    return out


def _y(values: list[float | None]) -> np.ndarray:
    return np.array([np.nan if v is None else v for v in values], dtype=float)


#: zoo model names as the figure prints them (the config's names are code)
MODEL_NAMES = {
    "paper_fcn": "paper's FCN",
    "khanna_fcn": "Khanna & Narayan FCN",
    "gru": "GRU",
    "transformer": "transformer",
    "minirocket": "MiniRocket + ridge",
}
RULE_NAMES = {"paper": "θ 0.90 from contact", "cv": "CV-chosen θ and start"}


def model_name(name: str) -> str:
    """A zoo model's printed name (the config name where none is set); a cross-fitted
    entry NAME@DEPLOYED (`preempt.analysis.zoo.evaluate_crossfit`) as `name, deployed`."""
    base, _, deployed = name.partition("@")
    printed = MODEL_NAMES.get(base, base)
    return f"{printed}, {deployed}" if deployed else printed


def single_models(models: dict[str, Any]) -> dict[str, Any]:
    """The zoo_train models of the curves, without their cross-fitted NAME@DEPLOYED
    entries: one line per model keeps the right panel readable (the cross-fits are rows
    of the zoo's table)."""
    return {k: v for k, v in models.items() if "@" not in k}


def make(
    curves: dict[str, Any],
    authors_s: float | None,
    bounds: dict[str, tuple[float, str]],
    out: Path,
    style: Style,
) -> dict[str, Path]:
    """Both panels at double-column width, one y range for both that no curve leaves."""
    models = curves.get("models") or {}
    fcn = curves.get("reference")
    if fcn not in models:
        fcn = next(iter(models), None)
    if fcn is None:
        raise FigureInputError("zoo_curves.json has no model; run stage zoo")
    # the legends get their own row: under the panels they would overlap each other
    fig, grid = style.print_figure(
        "double", 4.6, nrows=2, ncols=2, gridspec_kw={"height_ratios": [2.5, 1.35]}
    )
    (ax, bx), (ax_key, bx_key) = grid
    bx.sharey(ax)
    bx.tick_params(labelleft=False)
    ours = style.policy("ours")
    m = models[fcn]
    c = m["curves"]
    thr = np.asarray(c["thresholds"], dtype=float)
    name = model_name(fcn)
    ax.plot(thr, _y(c["verification_offset0_s"]), color=ours, lw=1.4, label="verification set")
    ax.plot(thr, _y(c["training_cv_s"]), color=ours, lw=1.1, ls="--", label="training set, CV")
    top = list(_y(c["verification_offset0_s"]))
    if "reactive" in bounds:
        v, form = bounds["reactive"]
        ax.axhline(v, color=style.policy("reactive"), lw=1.0, label=f"reactive ({form})")
        top.append(v)
    if "oracle" in bounds:
        v, form = bounds["oracle"]
        ax.axhline(v, color=style.policy("oracle"), lw=1.0, label=f"oracle ({form})")
    if not bounds:
        ax.plot([], [], " ", label="bounds: not in detect.json")
    # hollow markers, largest first, so a point that coincides with another stays visible
    pts = []
    if authors_s is not None:
        pts.append(
            (0.9, authors_s, "authors' detector (measured)", style.policy("preemptive"), "s")
        )
    p, o = m["paper_rule"], m["cv_rule"]
    if p["verification_s"] is not None:
        pts.append((p["threshold"], p["verification_s"], "ours at θ 0.90", ours, "o"))
    if o["verification_s"] is not None:
        label = f"ours, CV θ {o['threshold']:.2f} (+{o['start_offset_samples']} samples)"
        pts.append((o["threshold"], o["verification_s"], label, ours, "D"))
    best = curves.get("best")
    if best is not None and best.get("verification_eq1_s") is not None:
        rule = RULE_NAMES.get(best["rule"], best["rule"])
        label = f"best of zoo ({model_name(best['model'])}, {rule})"
        pts.append((best["threshold"], best["verification_eq1_s"], label, OKABE_ITO["black"], "*"))
    for x, yv, label, colour, marker in pts:
        filled = marker in ("s", "*")
        ax.scatter(
            [x],
            [yv],
            marker=marker,
            s={"o": 90, "D": 45, "s": 40, "*": 45}[marker],
            facecolor=colour if filled else "none",
            edgecolor=colour,
            linewidths=1.3,
            zorder=6 if marker == "*" else 5,
            label=label,
        )
        top.append(yv)
    ax.set_xlabel("decision threshold θ (probability)")
    ax.set_ylabel("predicted preemptive makespan (s)")
    ax.set_title(f"{name}: Eq. 1 against θ", loc="left")
    _legend_below(ax, ax_key)
    off_scale: list[tuple[str, np.ndarray, np.ndarray, str]] = []
    for k, (key, entry) in enumerate(single_models(models).items()):
        cc = entry["curves"]
        colour_name, dash = ZOO_LINES[k % len(ZOO_LINES)]
        colour = OKABE_ITO[colour_name]
        x = np.asarray(cc["thresholds"], dtype=float)
        yv = _y(cc["verification_offset0_s"])
        bx.plot(x, yv, color=colour, lw=1.2, ls=dash, label=f"{model_name(key)} ({_period(entry)})")
        off_scale.append((model_name(key), x, yv, colour))
        sel = entry["cv_rule"]
        if sel["verification_s"] is not None:
            bx.scatter(
                [sel["threshold"]],
                [sel["verification_s"]],
                color=colour,
                marker="D",
                s=25,
                zorder=5,
            )
    if "reactive" in bounds:
        bx.axhline(bounds["reactive"][0], color=style.policy("reactive"), lw=1.0)
    if "oracle" in bounds:
        bx.axhline(bounds["oracle"][0], color=style.policy("oracle"), lw=1.0)
    if authors_s is not None:
        bx.axhline(
            authors_s, color=style.policy("preemptive"), lw=1.0, ls=":", label="authors' detector"
        )
    bx.scatter([], [], color="0.3", marker="D", s=25, label="its CV-chosen θ")
    bx.set_xlabel("decision threshold θ (probability)")
    bx.set_title("every model, reactive verification set", loc="left")
    _legend_below(bx, bx_key)
    # the range of the left panel's curves and points; a zoo curve above it is named
    finite = [v for v in top if v is not None and np.isfinite(v)]
    y_top = 1.15 * max(finite) if finite else 200.0
    ax.set_ylim(0, y_top)
    _name_off_scale(bx, off_scale, y_top)
    ax.set_xlim(float(thr.min()) - 0.01, 1.005)
    bx.set_xlim(float(thr.min()) - 0.01, 1.005)
    return save_figure(fig, out, style)


def _legend_below(ax: Any, key: Any) -> None:
    """`ax`'s legend, in the empty axes `key` under it."""
    key.axis("off")
    key.legend(*ax.get_legend_handles_labels(), loc="upper left", frameon=False)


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
                f"▲ {name} above {y_top:.0f} s for θ {lo:.2f}–{hi:.2f} "
                f"(peak {y[peak]:.0f} s at θ {x[peak]:.2f})",
                colour,
            )
        )
    for k, (text, colour) in enumerate(lines):
        ax.text(0.03, 0.04 + 0.07 * k, text, transform=ax.transAxes, color=colour, va="bottom")


def _period(entry: dict[str, Any]) -> str:
    k = int(entry.get("decision_period", 1))
    return "every step" if k == 1 else f"every {k} steps"


def draw(
    name: str, inputs: Mapping[str, Path], out: Path, style: Style, params: Mapping[str, Any]
) -> dict[str, Path]:
    """`preempt figure fig_threshold --input curves=metrics/zoo_curves.json
    [--input stats=metrics/experiment_stats.json] [--input detect=metrics/detect.json]`."""
    del params
    if "curves" not in inputs:
        raise FigureInputError(f"{name}: needs --input curves=metrics/zoo_curves.json")
    curves = read_json(inputs["curves"], "the zoo's curves")
    authors = None
    if "stats" in inputs:
        authors = (read_json(inputs["stats"], "experiment statistics").get("preemptive") or {}).get(
            "makespan_mean_s"
        )
    elif curves.get("measured_preemptive_s") is not None:
        authors = curves["measured_preemptive_s"]
    detect = read_json(inputs["detect"], "detect metrics") if "detect" in inputs else None
    return make(curves, authors, _bounds(detect), Path(out), style)
