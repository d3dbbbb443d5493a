"""Fig. 2D: mean-time-to-X and confusion matrices of the reactive and preemptive runs.

Reads the detect stage's `metrics/detect.json`: `held_out` (our detector on the
reactive experiment: counts of TP, FN, TN, FP, NCS, NCF and MTS, MTF, MTN, MTP) and
`authors_detector` (the authors' recorded detector on the preemptive experiment: its
`label_x_decision` crosstab and MTN, MTP). One column per set that the file holds; a
set the stage has not produced (no trained model yet) is left out and named in the
title, never filled in. Time bars use the chain figures' colours (MTS green, MTF red,
MTN orange, MTP grey).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from preempt.figures.style import FigureInputError, Style, read_json, save_figure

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
    "held_out": "reactive experiment: our detector (held out)",
    "authors_detector": "preemptive experiment: the authors' recorded detector",
}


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


def make(detect: Mapping[str, Any], out_stem: str | Path, style: Style) -> dict[str, Path]:
    """Write the figure: one column (confusion matrix over time bars) per set."""
    sets = confusion_sets(detect)
    names = [s for s in SETS if s in sets]
    fig, axes = style.figure(
        nrows=2,
        ncols=len(names),
        figsize=(4.6 * len(names), 5.0),
        squeeze=False,
        gridspec_kw={"height_ratios": [1.2, 1.0]},
    )
    time_colour = {
        "mts_s": style.edges["success"],
        "mtf_s": style.edges["failure"],
        "mtn_s": style.edges["negative"],
        "mtp_s": style.palette["neutral"],
    }
    for col, name in enumerate(names):
        counts = sets[name]["counts"]
        grid = np.array([[counts[c] for c in row] for row in GRID], dtype=float)
        total = grid.sum()
        ax = axes[0, col]
        ax.imshow(
            grid / max(total, 1),
            cmap="Greys",  # not Blues: blue is the preemptive policy's colour
            vmin=0,
            # the largest cell at ~60 % grey, so black text stays legible on every cell
            vmax=1.6 * max(grid.max() / total, 1e-9) if total else 1,
        )
        for i, row in enumerate(GRID):
            for j, cell in enumerate(row):
                frac = grid[i, j] / total if total else float("nan")
                ax.text(
                    j,
                    i,
                    f"{_cell_label(name, cell)}\n{int(grid[i, j])}\n({frac:.1%})",
                    ha="center",
                    va="center",
                    fontsize=style.font_size - 1,
                    color="black",
                )
        ax.set_xticks(range(3), COLUMNS)
        ax.set_yticks(range(2), ROWS)
        ax.set_xlabel("first decision of the detector")
        # preempted attempts never finish: the files label them failures, truth unknown
        ax.set_ylabel("true outcome" if name == "held_out" else "outcome in the file")
        ax.grid(False)
        ax.set_title(f"{SETS[name]}\n{int(total)} attempts", loc="left", fontsize=style.font_size)
        bx = axes[1, col]
        times = sets[name]["times"]
        shown = [t for t in TIMES if times.get(t) is not None]
        y = np.arange(len(shown))
        values = [float(times[t]) for t in shown]
        bx.barh(y, values, color=[time_colour[t] for t in shown])
        for yi, v in zip(y, values, strict=True):
            bx.text(v, yi, f" {v:.1f} s", va="center", fontsize=style.font_size - 1)
        bx.set_yticks(y, [t[:-2].upper() for t in shown])
        bx.invert_yaxis()
        bx.set_xlabel("mean time (s)")
        bx.grid(axis="y", visible=False)
    top = max(
        [float(v) for s in sets.values() for v in s["times"].values() if v is not None] + [1.0]
    )
    for bx in axes[1]:
        bx.set_xlim(0, top * 1.25)  # one time scale for every set
    missing = [SETS[s] for s in SETS if s not in sets]
    title = "Mean time to X and confusion matrices"
    if missing:
        title += f"\n(not yet available: {'; '.join(missing)})"
    fig.suptitle(title, x=0.01, ha="left", fontsize=style.font_size + 1)
    fig.tight_layout()
    return save_figure(fig, out_stem, style)


def draw(
    name: str, inputs: Mapping[str, Path], out: Path, style: Style, params: Mapping[str, Any]
) -> dict[str, Path]:
    """`preempt figure fig2d_timing_confusion --input detect=metrics/detect.json`."""
    del name, params
    return make(read_json(inputs["detect"], "the detect metrics"), out, style)
