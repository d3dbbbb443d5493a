"""The training ablation's paired comparisons: does one arm train better than another?

Each `ablation.compare` entry compares two arms by seed. A seed fixes the validation
split and the initial weights, so the arms share both, and the per-seed differences
(alternative - baseline) remove that shared variation: their mean and SD (ddof 1), a
paired t-test, and each arm's own mean and seed spread. Numbers only; the rows are
`preempt.report.ablation`'s.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pandas as pd
from scipy import stats

#: metrics compared between arms (validation = the selection data; test_* held out)
COMPARED = (
    "val_loss",
    "val_window_auc",
    "val_window_bacc",
    "val_attempt_auc",
    "val_attempt_bacc",
    "val_eq1_preemptive_s",
    "test_eq1_preemptive_s",
)


def _by_seed(jobs: pd.DataFrame, config: str, metric: str) -> pd.Series:
    """One arm's `metric`, indexed by seed."""
    sel = jobs[jobs["config"] == config]
    if sel.empty:
        raise ValueError(f"ablation.compare: no jobs of arm {config!r}")
    return sel.set_index("seed")[metric].astype(float)


def paired(jobs: pd.DataFrame, baseline: str, alternative: str, metric: str) -> dict[str, Any]:
    """alternative - baseline, paired by seed: means, SDs (ddof 1), paired t-test."""
    a, b = _by_seed(jobs, baseline, metric), _by_seed(jobs, alternative, metric)
    seeds = sorted(set(a.dropna().index) & set(b.dropna().index))
    d = (b[seeds] - a[seeds]).to_numpy()
    n = len(seeds)
    sd = float(np.std(d, ddof=1)) if n > 1 else None
    p_value = None
    if n > 1 and sd is not None and sd > 0:
        p_value = float(stats.ttest_rel(b[seeds], a[seeds]).pvalue)
    return {
        "metric": metric,
        "seeds": [int(s) for s in seeds],
        "baseline_mean": float(a[seeds].mean()) if n else None,
        "baseline_sd": float(a[seeds].std(ddof=1)) if n > 1 else None,
        "alternative_mean": float(b[seeds].mean()) if n else None,
        "alternative_sd": float(b[seeds].std(ddof=1)) if n > 1 else None,
        "diff_mean": float(d.mean()) if n else None,
        "diff_sd": sd,
        "diff_per_seed": [float(x) for x in d],
        "paired_t_p": p_value,
    }


def compare(jobs: pd.DataFrame, comparisons: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Every configured comparison over the `COMPARED` metrics the jobs report."""
    out = []
    for c in comparisons:
        metrics = [m for m in COMPARED if m in jobs.columns and jobs[m].notna().any()]
        out.append(
            {
                "id": str(c["id"]),
                "baseline": str(c["baseline"]),
                "alternative": str(c["alternative"]),
                "metrics": {m: paired(jobs, c["baseline"], c["alternative"], m) for m in metrics},
            }
        )
    return out
