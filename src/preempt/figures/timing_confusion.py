"""Fig. 2D: mean-time-to-X and confusion matrices of the reactive and preemptive runs.

Reads the detect stage's `metrics/detect.json`: `held_out` (our detector on the
reactive experiment: counts of TP, FN, TN, FP, NCS, NCF and MTS, MTF, MTN, MTP) and
`authors_detector` (the authors' recorded detector on the preemptive experiment: its
`label_x_decision` crosstab and MTN, MTP). One column per set that the file holds; a
set the stage has not produced (no trained model yet) is left out and named in the
title, never filled in.

Below each matrix, every mean time from the attempts it averages (`decisions` =
metrics/detect_decisions.csv: our rows on the reactive set, the authors' on the
preemptive one): each attempt a dot, the mean on the middle half of the attempts (25th
to 75th percentile), and "mean ± SD (n)" written beside it; the means must equal
detect.json's (else the inputs are stale). MTS: the successes' durations; MTF: the
failures' durations (preemptive: only failures that ran to their end, FP and NCF: a
preempted one is cut at its MTN); MTN / MTP: the times of the Neg / Pos decisions.
Colours as in the chains (MTS green, MTF red, MTN orange, MTP grey)."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from preempt.detect.rule import NEG, POS
from preempt.figures.style import FigureInputError, Style, read_json, require_inputs, save_figure

#: rows = true outcome, columns = first decision; cell names of the paper
GRID = (("tp", "fn", "ncs"), ("fp", "tn", "ncf"))
COLUMNS = ("Pos", "Neg", "none")
ROWS = ("success", "failure")
AUTHORS_KEYS = {
    "tp": "success_pos",
    "fn": "success_neg",
    "ncs": "success_none",
    "fp": "failure_pos",
    "tn": "failure_neg",
    "ncf": "failure_none",
}
TIMES = ("mts_s", "mtf_s", "mtn_s", "mtp_s")
SETS = {
    "held_out": "reactive experiment:\nour detector (held out)",
    "authors_detector": "preemptive experiment:\nthe authors' recorded detector",
}
#: each set's rows of the decisions table: (source, set)
ROWS_OF = {"held_out": ("ours", "reactive"), "authors_detector": ("authors", "preemptive")}
TIME_LABELS = {"mts_s": "MTS", "mtf_s": "MTF", "mtn_s": "MTN", "mtp_s": "MTP"}
#: the preemptive MTF: failures that ran to their end (a preempted one stops at MTN)
AUTHORS_MTF = "MTF (not preempted)"


def confusion_sets(detect: Mapping[str, Any]) -> dict[str, dict[str, Any]]:
    """{set: {"counts": {tp..ncf}, "times": {mts_s..}}} for each set the file holds."""
    out: dict[str, dict[str, Any]] = {}
    held = detect.get("held_out")
    if isinstance(held, Mapping):
        try:
            counts = {k: int(held["counts"][k]) for k in AUTHORS_KEYS}
        except (KeyError, TypeError) as err:
            raise FigureInputError(
                f"detect JSON held_out.counts lacks {err}; rerun `dvc repro detect`"
            ) from err
        out["held_out"] = {"counts": counts, "times": {t: held.get(t) for t in TIMES}}
    authors = detect.get("authors_detector")
    if isinstance(authors, Mapping):
        table = authors.get("label_x_decision")
        if not isinstance(table, Mapping):
            raise FigureInputError("detect JSON authors_detector lacks label_x_decision")
        try:
            counts = {k: int(table[v]) for k, v in AUTHORS_KEYS.items()}
        except KeyError as err:
            raise FigureInputError(f"authors_detector.label_x_decision lacks {err}") from err
        out["authors_detector"] = {"counts": counts, "times": {t: authors.get(t) for t in TIMES}}
    if not out:
        raise FigureInputError("detect JSON has neither held_out nor authors_detector")
    return out


def time_samples(decisions: pd.DataFrame, set_name: str) -> dict[str, np.ndarray]:
    """The per-attempt times each mean of `set_name` averages (module docstring)."""
    source, which = ROWS_OF[set_name]
    rows = decisions[(decisions["source"] == source) & (decisions["set"] == which)]
    if rows.empty:
        raise FigureInputError(
            f"decisions table has no rows of source={source!r}, set={which!r}: rerun detect"
        )
    success = rows["success"].astype(str).str.lower().isin(("true", "1")).to_numpy()
    code = rows["code"].to_numpy(int)
    dur = rows["duration_s"].to_numpy(float)
    t = rows["decision_time_s"].to_numpy(float)
    ran_out = ~success & (code != NEG) if set_name == "authors_detector" else ~success
    return {
        "mts_s": dur[success],
        "mtf_s": dur[ran_out],
        "mtn_s": t[code == NEG],
        "mtp_s": t[code == POS],
    }


def _check_means(name: str, times: Mapping[str, Any], samples: Mapping[str, np.ndarray]) -> None:
    """The detect stage's means must be those of the attempts drawn (same inputs)."""
    for key, value in times.items():
        if value is None or (key == "mtf_s" and name == "authors_detector"):
            continue
        x = samples[key]
        if x.size == 0 or not np.isclose(float(np.mean(x)), float(value), rtol=1e-9, atol=1e-9):
            raise FigureInputError(
                f"{name}.{key} = {value} in detect.json, but the decisions table's "
                f"attempts give {np.mean(x) if x.size else 'none'}: rerun `dvc repro detect`"
            )


def _cell_label(set_name: str, cell: str) -> str:
    """A cell's name; under preemption a Neg ends the attempt, so FN cannot be observed.

    The paper says so too: in the preemptive experiment every Neg is preempted and the
    file records a failure, so its TN cell holds every Neg and its FN cell is empty.
    """
    if set_name == "authors_detector" and cell == "tn":
        return "preempted\n(TN or FN)"
    if set_name == "authors_detector" and cell == "fn":
        return "FN\n(unseen)"
    return cell.upper()


def _matrix(ax: Any, name: str, counts: Mapping[str, int], style: Style) -> None:
    """The 2 x 3 matrix of one set: counts and fractions in grey cells."""
    grid = np.array([[counts[c] for c in row] for row in GRID], dtype=float)
    total = grid.sum()
    ax.imshow(
        grid / max(total, 1),
        cmap="Greys",  # not Blues: blue is the preemptive policy's colour
        vmin=0,
        # the largest cell at ~60 % grey, so black text stays legible on every cell
        vmax=1.6 * max(grid.max() / total, 1e-9) if total else 1,
        aspect="auto",
    )
    for i, row in enumerate(GRID):
        for j, cell in enumerate(row):
            frac = grid[i, j] / total if total else float("nan")
            ax.text(
                j, i, f"{_cell_label(name, cell)}\n{int(grid[i, j])}\n{frac:.1%}",
                ha="center", va="center", fontsize=style.small_font, linespacing=0.95,
            )  # fmt: skip
    ax.set_xticks(range(3), COLUMNS)
    ax.set_yticks(range(2), ROWS)
    ax.set_xlabel("first decision of the detector")
    # preempted attempts never finish: the files label them failures, truth unknown
    ax.set_ylabel("true outcome" if name == "held_out" else "outcome in the file")
    ax.grid(False)
    ax.set_title(f"{SETS[name]}, {int(total)} attempts", loc="left", fontsize=style.font_size)


def _times(ax: Any, name: str, samples: Mapping[str, np.ndarray], style: Style) -> None:
    """Each attempt's time as a dot, the mean (◆) on the middle half of the attempts (bar);
    mean ± SD and n in the tick labels (the paper's numbers)."""
    colour = {
        "mts_s": style.edges["success"],
        "mtf_s": style.edges["failure"],
        "mtn_s": style.edges["negative"],
        "mtp_s": style.palette["neutral"],
    }
    rng = np.random.default_rng(0)  # jitter only: the figure is reproducible
    shown = [t for t in TIMES if samples[t].size]
    for y, key in enumerate(shown):
        x = samples[key]
        ax.scatter(x, y + rng.uniform(-0.25, 0.25, x.size), s=7, color=colour[key], alpha=0.6, lw=0)
        # the middle half of the attempts, not ± SD: an SD whisker runs past bimodal data
        q1, q3 = np.quantile(x, [0.25, 0.75])
        ax.plot([q1, q3], [y, y], color="black", lw=1.6, solid_capstyle="butt", zorder=3)
        ax.plot(float(np.mean(x)), y, "D", ms=4.5, color="black", mec="white", mew=0.6, zorder=4)
    labels = [TIME_LABELS[t] for t in shown]
    if name == "authors_detector" and "mtf_s" in shown:
        labels[shown.index("mtf_s")] = AUTHORS_MTF
    labels = [
        f"{label}\n{np.mean(samples[t]):.1f} ± {np.std(samples[t]):.1f} s\nn = {samples[t].size}"
        for label, t in zip(labels, shown, strict=True)
    ]
    ax.set_yticks(range(len(shown)), labels)
    ax.set_ylim(len(shown) - 0.5, -0.5)
    ax.set_xlabel("time in attempt (s)")
    ax.grid(axis="y", visible=False)


def make(
    detect: Mapping[str, Any], decisions: pd.DataFrame, out_stem: str | Path, style: Style
) -> dict[str, Path]:
    """Write the figure: one column (confusion matrix over the times) per set."""
    sets = confusion_sets(detect)
    names = [s for s in SETS if s in sets]
    fig, axes = style.print_figure(
        "double", 4.6, nrows=2, ncols=len(names), squeeze=False,
        gridspec_kw={"height_ratios": [1.0, 1.1]},
    )  # fmt: skip
    for col, name in enumerate(names):
        samples = time_samples(decisions, name)
        _check_means(name, sets[name]["times"], samples)
        _matrix(axes[0, col], name, sets[name]["counts"], style)
        _times(axes[1, col], name, samples, style)
    top = max(
        float(np.max(v)) for n in names for v in time_samples(decisions, n).values() if v.size
    )
    for bx in axes[1]:
        bx.set_xlim(0, top * 1.03)  # one time scale for every set
    missing = [SETS[s] for s in SETS if s not in sets]
    title = (
        "Confusion matrices and mean time to X: each attempt a dot, ◆ the mean, the bar the "
        "middle half\nof the attempts (25–75 %); mean ± SD and n attempts in the labels"
    )
    if missing:
        title += "\n(not yet available: " + "; ".join(m.replace("\n", " ") for m in missing) + ")"
    fig.suptitle(title, x=0.01, ha="left", fontsize=style.large_font)
    return save_figure(fig, out_stem, style)


def draw(
    name: str, inputs: Mapping[str, Path], out: Path, style: Style, params: Mapping[str, Any]
) -> dict[str, Path]:
    """`preempt figure fig2d_timing_confusion --input detect=... --input decisions=...`."""
    del params
    require_inputs(name, inputs, "detect", "decisions")
    detect = read_json(inputs["detect"], "the detect metrics")
    return make(detect, pd.read_csv(inputs["decisions"]), out, style)
