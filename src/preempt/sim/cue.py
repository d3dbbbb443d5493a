"""What separates successes from failures in the detector's view: real vs simulated attempts.

Why: a simulator whose failing and succeeding attempts give the same F/T picture after
contact trains a detector that cannot say Neg (issue 7). This measures, per attempt,
the level and spread of each channel in windows that start at the detected contact
(the first 7 s window the detector sees, and 7-20 s), the attempt-level AUC of each
such feature for telling failures from successes, and the median F_z / |F_xy| / |T_xy|
profile in 0.5 s bins after contact, for a store (real data) or a folder of attempt
CSVs (simulated data). docs/dataset.md and docs/simulator.md quote its output.

    python -m preempt.sim.cue --store data/store --raw data/sim/raw
"""

from __future__ import annotations

import argparse
import logging
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from preempt.columns import FT_COLUMNS as CHANNELS
from preempt.data.contact import ContactRule
from preempt.data.preprocess import Settings, build_store
from preempt.data.store import Store
from preempt.sim.config import SensorConfig

__all__ = [
    "attempt_features",
    "feature_auc",
    "median_profile",
    "traces_from_raw",
    "traces_from_store",
]

log = logging.getLogger(__name__)

#: windows in samples after contact (50 Hz): the first 7 s window, then 7-20 s
WINDOWS = ((0, 350), (350, 1000))
Trace = tuple[np.ndarray, int, bool]  # (ft (n, 6), contact index, failure)


def _traces(store: Any, experiment: str) -> list[Trace]:
    """(ft, contact index, failure) of the store's attempts of `experiment` with a contact."""
    rows = store.attempts[store.attempts["experiment"] == experiment]
    return [
        (
            store.ft[store.offsets[i] : store.offsets[i + 1]].astype(np.float64),
            int(r.contact_index),
            not r.success,
        )
        for i, r in rows.iterrows()
        if r.contact_index >= 0
    ]


def traces_from_store(path: str | Path, experiment: str = "training") -> list[Trace]:
    """The traces of a saved store (stage preprocess's output)."""
    return _traces(Store.load(path), experiment)


def traces_from_raw(folder: str | Path) -> list[Trace]:
    """The same from a folder of attempt CSVs, parsed as stage preprocess does."""
    folder = Path(folder)
    settings = Settings(experiments={"training": folder.name}, contact=ContactRule())
    return _traces(build_store(folder.parent, settings), "training")


def attempt_features(traces: Iterable[Trace]) -> pd.DataFrame:
    """One row per attempt: mean, SD and median |x| of each channel per window, + failure."""
    rows = []
    for ft, contact, failure in traces:
        row: dict[str, float | bool] = {"failure": failure}
        for a, b in WINDOWS:
            seg = ft[contact + a : contact + b]
            if len(seg) < 50:
                continue
            for j, name in enumerate(CHANNELS):
                row[f"{name}_mean_{a}"] = float(seg[:, j].mean())
                row[f"{name}_sd_{a}"] = float(seg[:, j].std())
                row[f"{name}_absmed_{a}"] = float(np.median(np.abs(seg[:, j])))
        rows.append(row)
    return pd.DataFrame(rows)


def feature_auc(features: pd.DataFrame) -> pd.DataFrame:
    """Per feature: median on successes and failures, AUC of failure (0.5 = no cue)."""
    fail = features["failure"].to_numpy(bool)
    out = []
    for col in features.columns.drop("failure"):
        x = features[col].to_numpy(np.float64)
        ok = np.isfinite(x)
        f, s = x[ok & fail], x[ok & ~fail]
        if len(f) == 0 or len(s) == 0:
            continue
        ranks = pd.Series(np.concatenate([f, s])).rank().to_numpy()
        auc = (ranks[: len(f)].sum() - len(f) * (len(f) + 1) / 2) / (len(f) * len(s))
        out.append((col, float(np.median(s)), float(np.median(f)), float(auc)))
    table = pd.DataFrame(
        out, columns=["feature", "success_median", "failure_median", "auc_failure"]
    )
    order = (table["auc_failure"] - 0.5).abs().sort_values(ascending=False).index
    return table.loc[order].reset_index(drop=True)


def median_profile(
    traces: list[Trace],
    bins: int = 30,
    bin_samples: int = 25,
    sample_period_s: float = SensorConfig.sample_period_s,
) -> pd.DataFrame:
    """Median over attempts of the per-bin medians of F_z, |F_xy|, |T_xy| after contact.

    The bins' times use the F/T sample period (the simulated sensor's, as the real one's).
    """
    t = np.arange(bins) * bin_samples * sample_period_s
    table = {"t_s": t}
    for label, want in (("success", False), ("failure", True)):
        chosen = [(ft, c) for ft, c, fail in traces if fail is want]
        stack = np.full((len(chosen), bins, 3), np.nan)
        for k, (ft, c) in enumerate(chosen):
            seg = ft[c : c + bins * bin_samples]
            n = len(seg) // bin_samples
            seg = seg[: n * bin_samples].reshape(n, bin_samples, 6)
            stack[k, :n, 0] = np.median(seg[:, :, 2], axis=1)
            stack[k, :n, 1] = np.median(np.hypot(seg[:, :, 0], seg[:, :, 1]), axis=1)
            stack[k, :n, 2] = np.median(np.hypot(seg[:, :, 3], seg[:, :, 4]), axis=1)
        with np.errstate(all="ignore"):
            med = np.nanmedian(stack, axis=0) if len(chosen) else np.full((bins, 3), np.nan)
        for j, name in enumerate(("F_z", "F_xy", "T_xy")):
            table[f"{label}_{name}"] = med[:, j]
    return pd.DataFrame(table)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m preempt.sim.cue",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--store", type=Path, help="a store (real data): its training attempts")
    parser.add_argument("--raw", type=Path, help="collect's output: its Twist-Training/ CSVs")
    parser.add_argument("--top", type=int, default=15, help="features to show (by |AUC - 0.5|)")
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    sources = []
    if args.store is not None:
        sources.append(("real", traces_from_store(args.store)))
    if args.raw is not None:
        sources.append(("sim", traces_from_raw(args.raw / "Twist-Training")))
    if not sources:
        parser.error("give --store and/or --raw")
    with pd.option_context("display.width", 160, "display.max_columns", 20):
        for name, traces in sources:
            n_fail = sum(t[2] for t in traces)
            log.info("== %s: %d successes, %d failures", name, len(traces) - n_fail, n_fail)
            log.info(
                "%s", feature_auc(attempt_features(traces)).head(args.top).round(3).to_string()
            )
            log.info("%s", median_profile(traces).iloc[::2].round(2).to_string(index=False))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
