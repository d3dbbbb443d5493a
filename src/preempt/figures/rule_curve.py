"""Your classifier's threshold curve: the figure of `preempt threshold SCORES --plot FILE`.

Eq. 1's predicted makespan (derived chain, unit step) on all the attempts of the scores
file against the threshold θ, one line per start offset δ; the reactive makespan of the
same attempts (Eq. 9, derived) as a line; the chosen rule with its cross-validated
(out-of-fold) prediction and bootstrap interval; the title names the CV (by session where
the file has sessions). Not a paper figure (no DVC stage).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from preempt.analysis.threshold import RuleChoice
from preempt.figures.style import OKABE_ITO, FigureInputError, Style, save_figure

#: one colour per start offset (orange and blue are the reactive and preemptive policies)
OFFSET_COLOURS = ("reddish_purple", "vermillion", "sky_blue", "black", "bluish_green")


def draw(choice: RuleChoice, out: Path, style: Style | None = None) -> Path:
    """Write the threshold curve to `out` (a .png path); return it."""
    out = Path(out)
    if out.suffix != ".png":
        raise FigureInputError(f"--plot {out}: give a .png file name")
    style = style or Style(formats=("png",))
    sel, grid = choice.selection, choice.grid
    fig, ax = style.figure(figsize=(7, 4.2))
    for d, delta in enumerate(grid.start_offsets):
        y = np.where(np.isfinite(sel.surface_s[d]), sel.surface_s[d], np.nan)
        colour = OKABE_ITO[OFFSET_COLOURS[d % len(OFFSET_COLOURS)]]
        ax.plot(grid.thresholds, y, lw=1.5, color=colour, label=f"in sample, from row {delta}")
    ax.axhline(choice.reactive_s, color=style.policy("reactive"), lw=1.2, label="reactive")
    if sel.cv_makespan_s is not None:
        lo, hi = choice.cv_interval_s
        err = [[sel.cv_makespan_s - lo], [hi - sel.cv_makespan_s]]
        ax.errorbar(
            [sel.threshold], [sel.cv_makespan_s], yerr=err, fmt="D", capsize=4,
            color=style.policy("preemptive"),
            label=f"chosen θ {sel.threshold:.3g}: CV {sel.cv_makespan_s:.1f} s "
            f"({100 * choice.interval_mass:.0f} % interval)",
        )  # fmt: skip
    ax.set_xlabel("decision threshold θ (abort when score > θ)")
    ax.set_ylabel("predicted preemptive makespan (s)")
    ax.set_title(f"{choice.attempts} attempts, {choice.cv_folds.describe()}")
    ax.legend(fontsize=style.font_size - 2)
    return save_figure(fig, out.with_suffix(""), style)["png"]
