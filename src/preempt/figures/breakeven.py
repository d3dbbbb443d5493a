"""Where preemption pays: the region plot of `preempt makespan breakeven --plot FILE`.

Two panels over the classifier qualities a user controls, everything else held at the
user's point (`preempt.makespan.breakeven.TaskPoint`): catch rate against false-abort rate,
and catch rate against the decision time MTN. Shaded blue where the preemptive policy
is faster (derived makespans, the calculator's number to use), orange where the
reactive one is; the break-even line between them; the user's point is an X. Not a
paper figure (no DVC stage): it is drawn for the user's own task.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.colors import ListedColormap

from preempt.figures.style import FigureInputError, Style, save_figure
from preempt.makespan.breakeven import TaskPoint, saving_grid

#: grid points per panel axis
RESOLUTION = 241


def _panel(
    ax: Axes,
    x: np.ndarray,
    y: np.ndarray,
    saved: np.ndarray,
    style: Style,
    xlabel: str,
    here: tuple[float, float],
) -> None:
    """Shade where `saved` > 0, draw the break-even contour and mark the user's point."""
    cmap = ListedColormap([style.policy("reactive"), style.policy("preemptive")])
    pays = np.where(np.isfinite(saved), (saved > 0).astype(float), np.nan)
    ax.pcolormesh(x, y, pays, cmap=cmap, vmin=0, vmax=1, alpha=0.35, shading="auto")
    if np.nanmin(saved) < 0 < np.nanmax(saved):
        ax.contour(x, y, saved, levels=[0.0], colors="black", linewidths=1.4)
    ax.scatter([here[0]], [here[1]], marker="X", s=90, color="black", zorder=5)
    ax.set_xlabel(xlabel)
    ax.set_ylabel("catch rate, P(Neg | failure)")


def draw(point: TaskPoint, out: Path, step_s: float, style: Style | None = None) -> Path:
    """Write the region figure to `out` (a .png path); return it."""
    out = Path(out)
    if out.suffix != ".png":
        raise FigureInputError(f"--plot {out}: give a .png file name")
    style = style or Style(formats=("png",))
    r = point.rates
    catch = np.linspace(0.0, 1.0 - r.undecided_failure_rate, RESOLUTION)
    false_abort = np.linspace(0.0, 1.0 - r.undecided_success_rate, RESOLUTION)
    longest = max(point.mts_s, point.mtf_s)
    mtn = np.linspace(longest / RESOLUTION, longest, RESOLUTION)
    fig, (ax, bx) = style.figure(ncols=2, figsize=(10, 4.2), sharey=True)
    kw = point.arrays("catch_rate", catch[:, None])
    kw["false_abort_rate"] = false_abort[None, :]
    here = (r.false_abort_rate, r.catch_rate)
    saved = saving_grid(**kw, step_s=step_s)
    _panel(ax, false_abort, catch, saved, style, "false-abort rate, P(Neg | success)", here)
    ax.set_title(
        f"at MTN {point.mtn_s:g} s, undecided {r.undecided_success_rate:g} of successes, "
        f"{r.undecided_failure_rate:g} of failures"
    )
    kw = point.arrays("catch_rate", catch[:, None])
    kw["mtn_s"] = mtn[None, :]
    saved = saving_grid(**kw, step_s=step_s)
    _panel(
        bx,
        mtn,
        catch,
        saved,
        style,
        "MTN, mean time to a negative (s)",
        (point.mtn_s, r.catch_rate),
    )
    bx.set_title(f"at false-abort rate {r.false_abort_rate:g}")
    fig.suptitle(
        f"Preemption pays in blue (p_success {r.p_success:g}, MTS {point.mts_s:g} s, "
        f"MTF {point.mtf_s:g} s; derived makespans, step {step_s:g} s)"
    )
    return save_figure(fig, out.with_suffix(""), style)["png"]
