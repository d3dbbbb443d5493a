"""Beyond the paper: the FCN's training curves (loss and AUC against epoch).

The paper says only that the classifier "was trained over 250 epochs". The train stage
logs every epoch through DVCLive (`metrics/train_live/plots/metrics/*.tsv`, one row per
logged step); this figure maps each row to its epoch through DVCLive's `epoch.tsv` and
draws, per epoch: the training and validation cross-entropy per window (left) and the
validation AUC per window and per attempt (right). The epoch of the checkpoint the stage
exported (`best_epoch` in `metrics/train.json`, chosen by `train.monitor`) is marked.

After fitting, the stage validates the exported checkpoint once more; DVCLive logs that
as one extra row past the last epoch, which is left out (its values are the best
epoch's, already drawn).

Inputs (`--input KEY=PATH`): `plots` (metrics/train_live/plots/metrics, the train
stage's DVCLive plots), `train` (metrics/train.json).
Params: `train.monitor`.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from preempt import config
from preempt.figures.style import OKABE_ITO, FigureInputError, Style, require_inputs, save_figure

__all__ = ["SERIES", "draw", "make", "per_epoch"]

#: (tsv under plots/metrics, label, panel, colour, line style); one legend holds both
#: panels, so no two series share a colour and a line style
SERIES = (
    ("train/window_ce", "training loss", "loss", OKABE_ITO["black"], "-"),
    ("val/loss", "validation loss", "loss", OKABE_ITO["sky_blue"], "-"),
    ("val/window_auc", "validation AUC, per window", "auc", OKABE_ITO["vermillion"], "-"),
    ("val/attempt_auc", "validation AUC, per attempt", "auc", OKABE_ITO["black"], "--"),
)


def _read_tsv(path: Path) -> pd.DataFrame:
    if not path.is_file():
        raise FigureInputError(f"{path}: missing; rerun `dvc repro train` (DVCLive writes it)")
    table = pd.read_csv(path, sep="\t")
    if "step" not in table.columns or len(table.columns) != 2:
        raise FigureInputError(f"{path}: expected DVCLive's two columns 'step' and a metric")
    return table


def per_epoch(plots: Path, epochs: int) -> pd.DataFrame:
    """One row per epoch (1-based, epochs completed), one column per series in SERIES.

    A metric row belongs to the epoch of the last `epoch.tsv` row at or before its step;
    rows that map to epoch index >= `epochs` (the post-fit validation) are dropped, and
    of several rows in one epoch the last is kept.
    """
    base = Path(plots)
    epoch = _read_tsv(base / "epoch.tsv").drop_duplicates("step", keep="last")
    epoch = epoch.sort_values("step", kind="stable")
    out = pd.DataFrame({"epoch": np.arange(1, epochs + 1)})
    for key, *_ in SERIES:
        table = _read_tsv(base / f"{key}.tsv").sort_values("step", kind="stable")
        merged = pd.merge_asof(table, epoch, on="step", direction="backward")
        merged = merged[merged["epoch"].notna() & (merged["epoch"] < epochs)]
        merged = merged.drop_duplicates("epoch", keep="last")
        values = dict(zip(merged["epoch"].astype(int) + 1, merged.iloc[:, 1], strict=True))
        out[key] = out["epoch"].map(values).astype(float)
    return out


#: what the checkpoint monitor selects, in words (others are shown as "best <monitor>")
MONITOR_WORDS = {"val/loss": "lowest validation loss", "val/window_auc": "highest validation AUC"}


def make(
    curves: pd.DataFrame, best_epoch: int, monitor: str, out: Path, style: Style
) -> dict[str, Path]:
    """Write the two-panel figure (double column); `best_epoch` (1-based) is marked in both.

    One legend under both panels: inside a panel it would cross the curves or the
    exported-epoch line wherever it is put.
    """
    fig, (loss_ax, auc_ax) = style.print_figure("double", 2.7, nrows=1, ncols=2)
    panels = {"loss": loss_ax, "auc": auc_ax}
    for key, label, panel, colour, ls in SERIES:
        panels[panel].plot(curves["epoch"], curves[key], color=colour, ls=ls, lw=1.0, label=label)
    chosen = MONITOR_WORDS.get(monitor, f"best {monitor}")
    for ax in panels.values():
        ax.axvline(
            best_epoch,
            color=style.palette["neutral"],
            ls="--",
            lw=1.0,
            label=f"exported: epoch {best_epoch} ({chosen})",
        )
        ax.set_xlabel("epoch")
        ax.set_xlim(0, int(curves["epoch"].max()) + 1)
    best = curves[curves["epoch"] == best_epoch]
    if not best.empty:
        loss_ax.plot(best_epoch, best["val/loss"], "*", ms=8, color="black", ls="")
        auc_ax.plot(best_epoch, best["val/window_auc"], "*", ms=8, color="black", ls="")
    loss_ax.set_ylabel("cross-entropy per window (nats)")
    loss_ax.set_ylim(bottom=0)
    auc_ax.set_ylabel("validation ROC AUC")
    auc_ax.set_ylim(min(0.5, float(np.nanmin(curves[["val/window_auc", "val/attempt_auc"]]))), 1.0)
    loss_ax.set_title("loss", loc="left")
    auc_ax.set_title("failure prediction (AUC)", loc="left")
    handles: dict[str, Any] = {}
    for ax in panels.values():
        for handle, label in zip(*ax.get_legend_handles_labels(), strict=True):
            handles.setdefault(label, handle)
    fig.legend(handles.values(), handles.keys(), loc="outside lower center", ncol=3, frameon=False)
    return save_figure(fig, out, style)


def draw(
    name: str, inputs: Mapping[str, Path], out: Path, style: Style, params: Mapping[str, Any]
) -> dict[str, Path]:
    """`preempt figure fig_training_curves`: inputs `plots`, `train`."""
    require_inputs(name, inputs, "plots", "train")
    summary = json.loads(Path(inputs["train"]).read_text())
    try:
        epochs, best_epoch = int(summary["epochs"]), int(summary["best_epoch"])
    except (KeyError, TypeError, ValueError) as err:
        raise FigureInputError(f"{inputs['train']}: lacks epochs/best_epoch ({err})") from err
    monitor = str(config.section(dict(params), "train", "monitor"))
    curves = per_epoch(Path(inputs["plots"]), epochs)
    return make(curves, best_epoch, monitor, out, style)
