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

Left: the paper's FCN (from the train stage): verification curve, training CV curve, and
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


def make(
    curves: dict[str, Any],
    authors_s: float | None,
    bounds: dict[str, tuple[float, str]],
    out: Path,
    style: Style,
) -> dict[str, Path]:
    models = curves.get("models") or {}
    fcn = curves.get("from_train_stage")
    if fcn not in models:
        fcn = next(iter(models), None)
    if fcn is None:
        raise FigureInputError("zoo_curves.json has no model; run stage zoo")
    fig, (ax, bx) = style.figure(ncols=2, figsize=(11, 4.2), sharey=True)
    ours = style.policy("ours")
    m = models[fcn]
    c = m["curves"]
    thr = np.asarray(c["thresholds"], dtype=float)
    ax.plot(thr, _y(c["verification_offset0_s"]), color=ours, lw=1.8, label=f"{fcn}: verification")
    ax.plot(thr, _y(c["training_cv_s"]), color=ours, lw=1.4, ls="--", label=f"{fcn}: training, CV")
    top = [v for v in _y(c["verification_offset0_s"]) if np.isfinite(v)]
    if "reactive" in bounds:
        v, form = bounds["reactive"]
        ax.axhline(v, color=style.policy("reactive"), lw=1.2, label=f"reactive bound ({form})")
        top.append(v)
    if "oracle" in bounds:
        v, form = bounds["oracle"]
        ax.axhline(v, color=style.policy("oracle"), lw=1.2, label=f"oracle bound ({form})")
    if not bounds:
        ax.plot([], [], " ", label="bounds: not in detect.json")
    pts = []
    if authors_s is not None:
        pts.append(
            (0.9, authors_s, "authors' detector (measured)", style.policy("preemptive"), "s")
        )
    p, o = m["paper_rule"], m["cv_rule"]
    if p["verification_s"] is not None:
        pts.append((p["threshold"], p["verification_s"], "ours at 0.90", ours, "o"))
    if o["verification_s"] is not None:
        label = f"ours optimised (θ {o['threshold']:.3g}, +{o['start_offset_samples']} samples)"
        pts.append((o["threshold"], o["verification_s"], label, ours, "D"))
    best = curves.get("best")
    if best is not None and best.get("verification_eq1_s") is not None:
        label = f"best of zoo: {best['model']}, {best['rule']} rule"
        pts.append((best["threshold"], best["verification_eq1_s"], label, OKABE_ITO["black"], "*"))
    for x, yv, label, colour, marker in pts:
        size = 140 if marker == "*" else 55
        ax.scatter([x], [yv], color=colour, marker=marker, s=size, zorder=5, label=label)
        top.append(yv)
    ax.set_xlabel("decision threshold θ (probability)")
    ax.set_ylabel("predicted preemptive makespan (s)")
    ax.set_title(f"{fcn}: Eq. 1 against threshold")
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=2, fontsize=style.font_size - 2)
    for k, (name, entry) in enumerate(models.items()):
        cc = entry["curves"]
        colour_name, dash = ZOO_LINES[k % len(ZOO_LINES)]
        colour = OKABE_ITO[colour_name]
        x = np.asarray(cc["thresholds"], dtype=float)
        yv = _y(cc["verification_offset0_s"])
        label = f"{name} (decision every {_period(entry)})"
        bx.plot(x, yv, color=colour, lw=1.6, ls=dash, label=label)
        sel = entry["cv_rule"]
        if sel["verification_s"] is not None:
            bx.scatter([sel["threshold"]], [sel["verification_s"]], color=colour, marker="D", s=40)
    if "reactive" in bounds:
        bx.axhline(bounds["reactive"][0], color=style.policy("reactive"), lw=1.2)
    if "oracle" in bounds:
        bx.axhline(bounds["oracle"][0], color=style.policy("oracle"), lw=1.2)
    if authors_s is not None:
        bx.axhline(
            authors_s, color=style.policy("preemptive"), lw=1.0, ls=":", label="authors' detector"
        )
    bx.set_xlabel("decision threshold θ (probability)")
    bx.set_title("zoo: verification, start at contact; ◆ CV rule (its own start)")
    bx.legend(loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=2, fontsize=style.font_size - 2)
    finite = [v for v in top if np.isfinite(v)]
    ax.set_ylim(0, 1.15 * max(finite) if finite else 200)
    ax.set_xlim(float(thr.min()) - 0.01, 1.0)
    bx.set_xlim(float(thr.min()) - 0.01, 1.0)
    return save_figure(fig, out, style)


def _period(entry: dict[str, Any]) -> str:
    k = int(entry.get("decision_period", 1))
    return "step" if k == 1 else f"{k} steps"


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
