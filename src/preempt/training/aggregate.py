"""Tabulate a Hydra sweep of `python -m preempt.stages.train -m ...`: mean ± SD over seeds.

Reads every `<sweep>/<job>/metrics.json` (written by each job; several sweeps may be
given), groups the jobs by their configuration (the job's Hydra overrides, from
`.hydra/overrides.yaml`, other than `seed=` and those shared by all jobs; an ablation
arm `+ablation/arm=NAME` is labelled NAME; the model name where nothing is left) and
writes `<out>/summary.csv` (one row per configuration: n seeds, mean and SD of each
metric), `summary.json` (the same plus every job's row), `summary.md` (mean ± SD) and
`summary.png` (bars with SD whiskers). SD is the sample SD (ddof 1); with one seed it
is left empty. A job's metrics are its fit's; stage `ablation_eval` adds to each row the
evaluation of the job's exported model (`extra`: the paper's rule and Eq. 1 on the
validation attempts; `test_*` on the held-out reactive set), which the table then
includes. No seconds: they are the timings record's, not a result.
"""

from __future__ import annotations

import json
import logging
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import yaml
from matplotlib.figure import Figure

from preempt import io
from preempt.errors import UserError

log = logging.getLogger(__name__)


class SweepError(UserError, ValueError):
    """A sweep folder holds no finished job, or a job's metrics.json is not JSON."""


#: metrics summarised (those present in the jobs' metrics.json)
METRICS = (
    "val_window_acc",
    "val_window_bacc",
    "val_window_auc",
    "val_attempt_acc",
    "val_attempt_bacc",
    "val_attempt_auc",
    "val_attempt_last_auc",
    "val_loss",
    "val_detect_tp",
    "val_detect_fn",
    "val_detect_tn",
    "val_detect_fp",
    "val_detect_ncs",
    "val_detect_ncf",
    "val_detect_mtn_s",
    "val_eq1_preemptive_s",
    "val_eq9_reactive_s",
    "val_eq1_saving_pct",
    "test_detect_mtn_s",
    "test_eq1_preemptive_s",
    "test_eq9_reactive_s",
    "test_eq1_saving_pct",
    "best_epoch",
    "global_steps",
    "parameters",
)
#: the override that names an ablation arm (conf/ablation/arm/NAME.yaml)
ARM_OVERRIDE = "+ablation/arm="
FIGURE_METRICS = ("val_window_auc", "val_attempt_auc", "val_window_bacc", "val_attempt_bacc")


def load_jobs(*sweeps: Path, extra: Callable[[Path], dict[str, Any]] | None = None) -> pd.DataFrame:
    """One row per job (its metrics.json, and `extra(job folder)` when given), with the
    job folder name and its `config`."""
    files = sorted(f for sweep in sweeps for f in sweep.glob("*/metrics.json"))
    if not files:
        raise SweepError(
            f"{', '.join(map(str, sweeps))}: no */metrics.json; pass the folder of a "
            "finished `python -m preempt.stages.train -m ...` sweep"
        )
    rows, overrides = [], []
    for f in files:
        try:
            metrics = json.loads(f.read_text())
        except json.JSONDecodeError as err:
            raise SweepError(f"{f}: not valid JSON ({err}); rerun that job") from err
        more = extra(f.parent) if extra is not None else {}
        rows.append({"job": f"{f.parent.parent.name}/{f.parent.name}", **metrics, **more})
        overrides.append(_overrides(f.parent))
    common = set.intersection(*overrides)
    for row, ov in zip(rows, overrides, strict=True):
        arm = sorted(o.removeprefix(ARM_OVERRIDE) for o in ov if o.startswith(ARM_OVERRIDE))
        label = " ".join(arm) if arm else " ".join(sorted(ov - common))
        row["config"] = label or str(row.get("model", row["job"]))
    return pd.DataFrame(rows)


def _overrides(job: Path) -> set[str]:
    """The job's Hydra overrides other than the seed (empty if it has no record)."""
    path = job / ".hydra" / "overrides.yaml"
    if not path.exists():
        return set()
    listed = yaml.safe_load(path.read_text()) or []
    return {str(o) for o in listed if not str(o).startswith("seed=")}


def summarise(jobs: pd.DataFrame) -> pd.DataFrame:
    """Per configuration: seeds, and mean/SD of each metric (`<metric>_mean`, `_sd`)."""
    present = [m for m in METRICS if m in jobs.columns]
    if "config" not in jobs.columns:
        jobs = jobs.assign(config=jobs["model"])
    grouped = jobs.groupby("config", sort=True)
    table = pd.DataFrame({"seeds": grouped["seed"].nunique()})
    for m in present:
        values = grouped[m].apply(lambda s: pd.to_numeric(s, errors="coerce"))
        table[f"{m}_mean"] = values.groupby(level=0).mean()
        table[f"{m}_sd"] = values.groupby(level=0).std(ddof=1)
    return table.reset_index()


def to_markdown(configurations: list[dict[str, Any]], metrics: list[str] | None = None) -> str:
    """Mean ± SD per configuration (all summarised metrics unless `metrics` names some).

    `configurations` are the records of `summary.json` (None where a value is undefined),
    so the report rebuilds the table from that file alone.
    """
    if metrics is None:
        keys = configurations[0] if configurations else {}
        metrics = [c[: -len("_mean")] for c in keys if c.endswith("_mean")]
    lines = [
        "| configuration | seeds | " + " | ".join(metrics) + " |",
        "| --- | --- | " + " | ".join("---" for _ in metrics) + " |",
    ]
    for r in configurations:
        cells = []
        for m in metrics:
            mean, sd = r[f"{m}_mean"], r[f"{m}_sd"]
            if mean is None:
                cells.append("—")
                continue
            text = f"{mean:.0f}" if m == "parameters" else f"{mean:.4g}"
            cells.append(text + ("" if sd is None else f" ± {sd:.2g}"))
        lines.append(f"| {r['config']} | {int(r['seeds'])} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def figure(table: pd.DataFrame, path: Path) -> None:
    """Bars of the validation metrics per configuration, SD whiskers (summary.png)."""
    metrics = [m for m in FIGURE_METRICS if f"{m}_mean" in table.columns]
    fig = Figure(figsize=(1.5 + 1.6 * len(metrics), 3.2))
    ax = fig.subplots()
    width = 0.8 / max(len(table), 1)
    x = np.arange(len(metrics))
    for k, (_, r) in enumerate(table.iterrows()):
        means = [r[f"{m}_mean"] for m in metrics]
        sds = [0.0 if pd.isna(r[f"{m}_sd"]) else r[f"{m}_sd"] for m in metrics]
        ax.bar(x + k * width, means, width, yerr=sds, capsize=3, label=r["config"])
    ax.set_xticks(x + width * (len(table) - 1) / 2, [m.removeprefix("val_") for m in metrics])
    ax.set_ylim(0, 1)
    ax.set_ylabel("validation (mean ± SD over seeds)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    with io.atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=120)


def _records(frame: pd.DataFrame) -> list[dict[str, Any]]:
    """JSON-safe records (NaN -> None)."""
    clean = frame.astype(object).where(pd.notna(frame), None)
    return [dict(r) for r in clean.to_dict(orient="records")]


def write_summary(jobs: pd.DataFrame, out: Path, png: bool = True) -> pd.DataFrame:
    """`summary.{csv,json,md}` (and `.png`) of the jobs into `out`; returns the table."""
    table = summarise(jobs)
    with io.atomic_path(out / "summary.csv") as tmp:
        table.to_csv(tmp, index=False)
    keep = ["job", "config", "model", "seed", *(m for m in METRICS if m in jobs.columns)]
    configurations = _records(table)
    io.write_json(
        out / "summary.json",
        {"configurations": configurations, "jobs": _records(jobs[keep])},
    )
    io.write_text(out / "summary.md", to_markdown(configurations))
    if png:
        figure(table, out / "summary.png")
    log.info("wrote %s/summary.*: %d configurations, %d jobs", out, len(table), len(jobs))
    return table
