"""Fig. 2C: a sample task execution with and without prediction, on the same attempts.

The paper's caption: "Sample task execution with and without error prediction. Failing
early may reduce makespan even in the case of false negatives." The two experiments ran
different episodes, so pairing a reactive episode with a preemptive one compares
unrelated tasks. Here each pair is ONE recorded reactive episode drawn twice: as it ran
(every attempt to its end) and replayed under our detector's preemption (the
counterfactual replay of `preempt.analysis.replay`: an attempt decided Neg costs its
decision time; a false negative cuts the episode's success, so the episode needs more
attempts than the data holds, drawn as one hatched bar of their expected time, the
replay's renewal mean over all reactive attempts).

Which episodes (the stated rule, in the figure): of the reactive episodes with at least
2 attempts (where the policies can differ; the paper's Kruskal-Wallis test keeps the
same ones), the one of median recorded makespan; and of the episodes in which our
detector makes a false negative, the one of median recorded makespan (lower median,
ties by episode number; `preempt.figures.exemplars`). Time on task is the sum of attempt
times (`stats.time_source`), as in the stats stage.

Inputs: `store` (the episodes), `decisions` (metrics/detect_decisions.csv, rows
`source == "ours"`, `set == "reactive"`).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from matplotlib.patches import Patch

from preempt.analysis.replay import expected_makespan, policy_costs
from preempt.detect.confusion import cells
from preempt.figures.episodes import Conventions, load_attempts, policy_episodes
from preempt.figures.exemplars import median_row
from preempt.figures.style import FigureInputError, Style, require_inputs, save_figure

#: attempts with fewer than this are the same under both policies
MIN_ATTEMPTS = 2
CELL_NAMES = {"tp": "TP", "fn": "FN", "tn": "TN", "fp": "FP", "ncs": "NCS", "ncf": "NCF"}
#: bars narrower than this (s) carry no text
LABEL_MIN_S = 10.0


@dataclass(frozen=True)
class Pair:
    """One reactive episode as recorded and as replayed under our detector."""

    title: str
    episode: int
    recorded: pd.DataFrame  # attempt_id, start_s, duration_s, outcome, cell
    replayed: pd.DataFrame  # the same, cut at each Neg; a last row "remainder" after an FN
    recorded_s: float
    replayed_s: float


def our_reactive(decisions: pd.DataFrame) -> pd.DataFrame:
    """Our detector's reactive rows with each attempt's cell, cost and cut-success flag."""
    rows = decisions[(decisions["source"] == "ours") & (decisions["set"] == "reactive")]
    if rows.empty:
        raise FigureInputError(
            "decisions table has no rows with source='ours', set='reactive': "
            "the detect stage needs a trained model (`dvc repro train detect`)"
        )
    success = rows["success"].astype(str).str.lower().isin(("true", "1")).to_numpy()
    code = rows["code"].to_numpy(int)
    cost, ends, cut = policy_costs(
        success, code, rows["decision_time_s"].to_numpy(float), rows["duration_s"].to_numpy(float)
    )
    return pd.DataFrame(
        {
            "success": success,
            "cell": cells(success, code),
            "duration_s": rows["duration_s"].to_numpy(float),
            "decision_time_s": rows["decision_time_s"].to_numpy(float),
            "cost_s": cost,
            "ends": ends,
            "cut": cut,
        },
        index=pd.Index(rows["attempt_id"].to_numpy(int), name="attempt_id"),
    )


def _bars(rows: pd.DataFrame, cost: np.ndarray, outcome: np.ndarray) -> pd.DataFrame:
    starts = np.concatenate([[0.0], np.cumsum(cost)[:-1]])
    return pd.DataFrame(
        {
            "attempt_id": rows.index.to_numpy(),
            "start_s": starts,
            "duration_s": cost,
            "outcome": outcome,
            "cell": rows["cell"].to_numpy(),
            "decision_s": np.where(rows["cost_s"] < rows["duration_s"], rows["cost_s"], np.nan),
        }
    )


def pair(ours: pd.DataFrame, ids: np.ndarray, episode: int, title: str, tail_s: float) -> Pair:
    """The episode's attempts (in order) recorded and replayed; `tail_s` after an FN."""
    rows = ours.loc[ids]
    recorded = _bars(
        rows, rows["duration_s"].to_numpy(), np.where(rows["success"], "success", "failure")
    )
    cut_outcome = np.where(
        rows["cost_s"] < rows["duration_s"],
        "preempted",
        np.where(rows["success"], "success", "failure"),
    )
    replayed = _bars(rows, rows["cost_s"].to_numpy(), cut_outcome)
    if rows["cut"].any():  # the success was cut: the rest is the replay's expected time
        end = float(replayed["start_s"].iloc[-1] + replayed["duration_s"].iloc[-1])
        tail = {"attempt_id": -1, "start_s": end, "duration_s": tail_s}
        tail |= {"outcome": "remainder", "cell": "", "decision_s": np.nan}
        replayed = pd.concat([replayed, pd.DataFrame([tail])], ignore_index=True)
    return Pair(
        title=title,
        episode=episode,
        recorded=recorded,
        replayed=replayed,
        recorded_s=float(recorded["duration_s"].sum()),
        replayed_s=float(replayed["duration_s"].sum()),
    )


def pick_pairs(attempts: pd.DataFrame, decisions: pd.DataFrame, conv: Conventions) -> list[Pair]:
    """The two exemplar episodes (module docstring), each recorded and replayed."""
    episodes = policy_episodes(attempts, conv)["reactive"]
    ours = our_reactive(decisions)
    of = episodes.attempt_episode
    members = {k: of.index[of == k].to_numpy() for k in episodes.table["episode"]}
    missing = set(np.concatenate(list(members.values()))) - set(ours.index)
    if missing:
        raise FigureInputError(
            f"{len(missing)} reactive attempts have no decision of ours: rerun `dvc repro detect`"
        )
    order = attempts["start_time"]
    members = {
        k: ids[np.argsort(order.loc[ids].to_numpy(), kind="stable")] for k, ids in members.items()
    }
    table = episodes.table.assign(
        has_fn=[
            bool((ours.loc[members[k], "cell"] == "fn").any()) for k in episodes.table["episode"]
        ]
    )
    tail = expected_makespan(ours["cost_s"].to_numpy(), ours["ends"].to_numpy())
    groups = [
        (table[table["n_attempts"] >= MIN_ATTEMPTS], f"episodes with ≥ {MIN_ATTEMPTS} attempts"),
        (table[table["has_fn"]], "episodes with a false negative"),
    ]
    pairs = []
    for group, words in groups:
        if group.empty:
            continue
        k = int(median_row(group, "makespan_s", "episode")["episode"])
        every = [pair(ours, members[j], j, "", tail) for j in group["episode"]]
        shorter = sum(q.replayed_s < q.recorded_s for q in every)
        title = (
            f"Episode {k}: median recorded makespan of the {len(group)} {words}; "
            f"replay shorter in {shorter} of them"
        )
        pairs.append(pair(ours, members[k], k, title, tail))
    if not pairs:
        raise FigureInputError("no reactive episode has 2 attempts or a false negative")
    return pairs


def _draw_row(ax: Any, y: float, bars: pd.DataFrame, style: Style) -> None:
    colours = {**style.outcomes, "remainder": "white"}
    for b in bars.itertuples():
        remainder = b.outcome == "remainder"
        ax.barh(
            y, b.duration_s, left=b.start_s, height=0.62, color=colours[b.outcome],
            edgecolor=style.palette["neutral"] if remainder else "white",
            hatch="///" if remainder else None, lw=0.8,
        )  # fmt: skip
        if b.duration_s >= LABEL_MIN_S:
            text = (
                "expected\nremainder"
                if remainder
                else f"{CELL_NAMES[b.cell]}\n{b.duration_s:.0f} s"
            )
            ax.text(
                b.start_s + b.duration_s / 2, y, text, ha="center", va="center",
                fontsize=style.small_font, linespacing=0.9,
            )  # fmt: skip
        if np.isfinite(b.decision_s):
            ax.plot(b.start_s + b.decision_s, y + 0.42, "v", color="black", ms=4)


def make(pairs: list[Pair], out_stem: str | Path, style: Style) -> dict[str, Path]:
    """Write the figure: per pair, the recorded episode over its replay."""
    fig, axes = style.print_figure(
        "double", 1.25 + 1.05 * len(pairs), nrows=len(pairs), ncols=1, sharex=True, squeeze=False
    )
    for ax, p in zip(axes[:, 0], pairs, strict=True):
        rows = [
            ("replayed with\nour detector", p.replayed, style.policy("preemptive"), p.replayed_s)
        ]
        rows.append(("recorded\n(reactive)", p.recorded, style.policy("reactive"), p.recorded_s))
        for y, (_, bars, colour, total) in enumerate(rows):
            _draw_row(ax, y, bars, style)
            ax.plot([total, total], [y - 0.4, y + 0.4], color=colour, lw=2.0)
            text = f"{total:.1f} s" + (f"\n({total - p.recorded_s:+.1f} s)" if y == 0 else "")
            ax.text(total + 2, y, text, va="center", color=colour, fontsize=style.small_font)
        ax.set_yticks([0, 1], [r[0] for r in rows])
        for tick, r in zip(ax.get_yticklabels(), rows, strict=True):
            tick.set_color(r[2])
        ax.set_ylim(-0.55, 1.6)
        ax.grid(axis="y", visible=False)
        ax.set_title(p.title, loc="left", fontsize=style.font_size)
    top = max(max(p.recorded_s, p.replayed_s) for p in pairs)
    axes[-1, 0].set_xlim(0, top * 1.12)
    axes[-1, 0].set_xlabel("time on task (s; attempt times summed, resets excluded)")
    handles = [Patch(color=style.outcomes[o], label=o) for o in ("failure", "preempted", "success")]
    tails = [float(b.duration_s) for p in pairs for b in p.replayed.itertuples() if b.cell == ""]
    if tails:
        handles.append(
            Patch(facecolor="white", edgecolor=style.palette["neutral"], hatch="///",
                  label=f"after a cut success: expected time ({tails[0]:.1f} s)")
        )  # fmt: skip
    handles.append(axes[0, 0].plot([], [], "v", color="black", ms=4, label="Neg decision")[0])
    fig.legend(handles=handles, loc="outside lower center", ncol=5, frameon=False)
    fig.suptitle(
        "Recorded reactive episodes and the same attempts replayed under our detector "
        "(in the bars: our detector's outcome)",
        x=0.01, ha="left", fontsize=style.font_size,
    )  # fmt: skip
    return save_figure(fig, out_stem, style)


def draw(
    name: str, inputs: Mapping[str, Path], out: Path, style: Style, params: Mapping[str, Any]
) -> dict[str, Path]:
    """`preempt figure fig2c_timeline --input store=data/store --input decisions=...`."""
    require_inputs(name, inputs, "store", "decisions")
    pairs = pick_pairs(
        load_attempts(inputs["store"]),
        pd.read_csv(inputs["decisions"]),
        Conventions.from_params(params),
    )
    return make(pairs, out, style)
