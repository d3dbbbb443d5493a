"""fig_sim_calibration: simulated success rate against lateral pose noise (stage sim_calibration).

Inputs: `calibration` = metrics/sim/calibration.json (per noise level: success rate,
Wilson 95 % interval, the Rayleigh prediction of the fitted capture offset r50),
`table` = metrics/sim/calibration.csv (one row per scripted attempt: offset, success).
Left: success rate with its Wilson interval per noise SD, the Rayleigh curve of r50,
the paper's noise SD (0.875 mm) and the paper's training success rate (1 - 43.6 %)
marked, each level's number of attempts n under its tick. Right: each attempt's
success against its radial offset, with r50.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from preempt import config
from preempt.figures.style import FigureInputError, Style, require_inputs, save_figure
from preempt.paper import PRINTED


def make(
    summary: dict[str, Any],
    table: pd.DataFrame,
    out: Path,
    style: Style,
    paper_failure: float,
    paper_sd_mm: float,
) -> dict[str, Path]:
    levels = summary.get("levels") or []
    if not levels:
        raise FigureInputError("calibration.json has no levels; rerun `dvc repro sim_calibration`")
    sd = np.array([lv["noise_sd_mm"] for lv in levels], dtype=float)
    rate = np.array([lv["success_rate"] for lv in levels], dtype=float)
    low = np.array([lv["ci95_low"] for lv in levels], dtype=float)
    high = np.array([lv["ci95_high"] for lv in levels], dtype=float)
    n = np.array([lv["attempts"] for lv in levels], dtype=int)
    r50 = summary.get("r50_mm")
    fig, (ax, bx) = style.print_figure("double", 3.0, ncols=2)
    colour = style.policy("reactive")
    ax.errorbar(
        sd,
        rate,
        yerr=np.clip([rate - low, high - rate], 0.0, None),  # Wilson at p = 1: rounding
        fmt="o",
        color=colour,
        capsize=3,
        label="simulated (Wilson 95 % CI)",
    )
    ax.set_xticks(sd, [f"{x:g}\nn = {k}" for x, k in zip(sd, n, strict=True)])
    if r50 is not None:
        grid = np.linspace(max(sd.min(), 1e-3), sd.max() * 1.05, 200)
        ax.plot(
            grid,
            1 - np.exp(-(r50**2) / (2 * grid**2)),
            color=style.policy("neutral"),
            lw=1.2,
            ls="--",
            label=f"Rayleigh, capture radius r50 = {r50:.2f} mm",
        )
    ax.axvline(paper_sd_mm, color="black", lw=0.8, ls=":")
    ax.axhline(
        1 - paper_failure,
        color="black",
        lw=1.2,
        ls="-.",
        label=f"paper's training success rate ({1 - paper_failure:.3f})",
    )
    ax.annotate(
        f"paper's noise SD\n{paper_sd_mm:g} mm",
        (paper_sd_mm, 0.88),
        xytext=(4, 0),
        textcoords="offset points",
        fontsize=style.small_font,
    )
    ax.set_xlabel("lateral pose noise SD per axis (mm)")
    ax.set_ylabel("success rate of the scripted attempt")
    ax.set_ylim(0, 1.05)
    ax.legend(loc="lower left", frameon=False)
    ax.set_title("Success against pose noise", loc="left")

    ok = table["success"].to_numpy(bool)
    r = table["offset_mm"].to_numpy(float)
    jitter = np.random.default_rng(0).uniform(-0.06, 0.06, len(r))
    bx.scatter(r[ok], 1 + jitter[ok], s=5, color=style.outcomes["success"], alpha=0.7)
    bx.scatter(r[~ok], jitter[~ok], s=5, color=style.outcomes["failure"], alpha=0.7)
    if r50 is not None:
        bx.axvline(r50, color="black", lw=0.8, ls="--")
        bx.annotate(
            f"r50 = {r50:.2f} mm",
            (r50, 0.5),
            xytext=(4, 0),
            textcoords="offset points",
            fontsize=style.small_font,
        )
    bx.set_yticks([0, 1], ["failed", "seated"])
    bx.set_xlabel("radial offset of the hole (mm)")
    bx.set_ylabel("outcome")
    bx.set_title(f"Each attempt ({len(r)})", loc="left")
    return save_figure(fig, out, style)


def draw(
    name: str, inputs: Mapping[str, Path], out: Path, style: Style, params: Mapping[str, Any]
) -> dict[str, Path]:
    """`preempt figure fig_sim_calibration --input calibration=... --input table=...`."""
    require_inputs(name, inputs, "calibration", "table")
    summary = json.loads(Path(inputs["calibration"]).read_text())
    table = pd.read_csv(inputs["table"])
    lateral_mm = float(config.section(dict(params), "sim", "lateral_sd")) * 1e3
    paper_failure = float(PRINTED["training_failure_rate"][0])
    return make(summary, table, out, style, paper_failure, lateral_mm)
