"""Stage `ablation`: a Hydra multirun of the training over arms x seeds, then the table.

The grid is params `ablation` (conf/ablation/<name>.yaml): each arm is a config of
conf/ablation/arm/ (a model, a sampling, the arm's epoch budget from
`ablation.<sampling>`), each seed one job. One multirun runs them all

    python -m preempt.train -m ablation=<name> +ablation/arm=A,B,... seed=0,1,... \\
        +store=<store> hydra.sweep.dir=<runs> [hydra/launcher=joblib_local]

(so the jobs compose conf/, like any sweep; `ablation.name` picks the budget), and
`preempt.training.aggregate` tabulates it into `--out` (summary.{csv,json,md}: mean ± SD
over seeds, including the downstream makespan of `preempt.training.downstream`). Each
`ablation.compare` entry is a paired comparison of two arms by seed (a seed fixes the
validation split and the initial weights, so arms share both): mean and SD of the
per-seed differences, a paired t-test, and each arm's own seed spread, written to
comparison.json and as results rows `ablation_<id>_*` (`--results`).
"""

from __future__ import annotations

import argparse
import logging
import os
import subprocess
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

from preempt import io
from preempt.paths import PARAMS_FILE, RESULTS_FRAGMENT_DIR, STORE_DIR

if TYPE_CHECKING:
    import pandas as pd

log = logging.getLogger(__name__)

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
#: metrics that become results rows (per comparison): row id suffix, quantity, unit
ROWS = {
    "val_eq1_preemptive_s": (
        "makespan_diff_s",
        "Eq. 1 preemptive makespan on the validation attempts",
        "s",
    ),
    "val_attempt_auc": (
        "attempt_auc_diff",
        "per-attempt ROC AUC (mean P(failure)) on the validation attempts",
        "1",
    ),
}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--store", type=Path, default=STORE_DIR, help="the Store (data/store)")
    parser.add_argument(
        "--runs",
        type=Path,
        default=Path("runs/ablation"),
        help="Hydra sweep dir (replaced if preempt wrote it, or with --force)",
    )
    parser.add_argument(
        "--out", type=Path, default=Path("metrics/ablation"), help="summary + comparison"
    )
    parser.add_argument(
        "--results",
        type=Path,
        default=RESULTS_FRAGMENT_DIR / "ablation.json",
        help="results rows ablation_<id>_*",
    )
    parser.add_argument("--params", type=Path, default=PARAMS_FILE, help="params.yaml")
    parser.add_argument("--force", action="store_true", help=io.FORCE_HELP)


#: sections of params.yaml whose values are passed to every job (the jobs compose conf/,
#: so a `dvc exp run -S detect.threshold=...` reaches them only this way)
PINNED = ("ablation", "detect", "stats.time_source", "data.window", "data.sample_period_s")


def _value(v: Any) -> str:
    """A scalar as a Hydra override value."""
    import json

    if v is None:
        return "null"
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int | float):
        return repr(v)
    return json.dumps(str(v))  # a quoted string


def pinned_overrides(params: dict[str, Any]) -> list[str]:
    """`key=value` for every scalar under `PINNED` in params (lists are left out)."""
    out: list[str] = []

    def walk(prefix: str, node: Any) -> None:
        if isinstance(node, dict):
            for k, v in node.items():
                walk(f"{prefix}.{k}", v)
        elif not isinstance(node, list):
            out.append(f"{prefix}={_value(node)}")

    for key in PINNED:
        node: Any = params
        for part in key.split("."):
            node = node[part]
        walk(key, node)
    return out


def sweep_command(
    ablation: dict[str, Any], store: Path, runs: Path, pinned: list[str] | None = None
) -> list[str]:
    """The `python -m preempt.train -m ...` command line of the grid."""
    pinned = pinned or []
    arms = [str(a) for a in ablation["arms"]]
    seeds = [str(int(s)) for s in ablation["seeds"]]
    if not arms or not seeds:
        raise ValueError("params ablation: 'arms' and 'seeds' must not be empty")
    cmd = [
        sys.executable,
        "-m",
        "preempt.train",
        "-m",
        f"ablation={ablation['name']}",
        "+ablation/arm=" + ",".join(arms),
        "seed=" + ",".join(seeds),
        f"+store={store.resolve()}",
        f"hydra.sweep.dir={runs.resolve()}",
        f"train.threads={int(ablation.get('threads', 1))}",
        *pinned,
    ]
    n_jobs = int(ablation.get("n_jobs", 1))
    if n_jobs > 1:
        cmd += ["hydra/launcher=joblib_local", f"hydra.launcher.n_jobs={n_jobs}"]
    return cmd


def paired(jobs: pd.DataFrame, baseline: str, alternative: str, metric: str) -> dict[str, Any]:
    """alternative - baseline, paired by seed: means, SDs (ddof 1), paired t-test."""
    import numpy as np
    from scipy import stats

    def by_seed(config: str) -> pd.Series:
        sel = jobs[jobs["config"] == config]
        if sel.empty:
            raise ValueError(f"ablation.compare: no jobs of arm {config!r}")
        return sel.set_index("seed")[metric].astype(float)

    a, b = by_seed(baseline), by_seed(alternative)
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


def _g(x: float | None, digits: int = 3) -> str:
    return "—" if x is None else f"{x:.{digits}g}"


def results_fragment(
    comparisons: list[dict[str, Any]], table: pd.DataFrame, ablation: dict[str, Any]
) -> Any:
    """Rows `ablation_<id>_<metric>_diff` (alternative - baseline, mean over seeds)."""
    from preempt.results import Fragment, Row, Section
    from preempt.training.aggregate import to_markdown

    budget = (
        f"budget `ablation={ablation['name']}`: {ablation['max_attempts']} training attempts "
        f"(val fraction {ablation['val_fraction']}), stream <= {ablation['stream']['max_epochs']} "
        f"epochs, windows <= {ablation['windows']['max_epochs']}, early stopping on val/loss"
    )
    rows = []
    for c in comparisons:
        for metric, (suffix, quantity, unit) in ROWS.items():
            r = c["metrics"].get(metric)
            if r is None or r["diff_mean"] is None:
                continue
            rows.append(
                Row(
                    id=f"ablation_{c['id']}_{suffix}",
                    quantity=f"{quantity}: {c['alternative']} - {c['baseline']}",
                    paper=None,
                    reproduced=r["diff_mean"],
                    unit=unit,
                    note=(
                        f"paired over seeds {r['seeds']}: difference SD {_g(r['diff_sd'])}, "
                        f"paired t p = {_g(r['paired_t_p'])}; {c['baseline']} "
                        f"{_g(r['baseline_mean'], 4)} ± {_g(r['baseline_sd'])}, "
                        f"{c['alternative']} {_g(r['alternative_mean'], 4)} ± "
                        f"{_g(r['alternative_sd'])} (mean ± SD over seeds); {budget}"
                    ),
                )
            )
    shown = [
        "val_loss",
        "val_window_auc",
        "val_attempt_auc",
        "val_attempt_bacc",
        "val_eq1_preemptive_s",
        "val_eq9_reactive_s",
        "test_eq1_preemptive_s",
        "best_epoch",
        "global_steps",
        "fit_wall_s",
    ]
    shown = [m for m in shown if f"{m}_mean" in table.columns]
    section = Section(
        "Training ablation (stage ablation)",
        f"Mean ± SD over seeds at each job's best validation checkpoint; {budget}. "
        "`val_*` on the validation attempts (selection data), `test_*` on the held-out "
        "reactive experiment (never selected on). Eq. 1: derived chain, unit step, the "
        "paper's rule (params detect).\n\n" + to_markdown(table, shown),
    )
    return Fragment(rows=rows, sections=[section])


def run(args: argparse.Namespace) -> int:
    from preempt import config
    from preempt.training.aggregate import load_jobs, write_summary

    params = config.load_params(args.params)
    ablation = config.section(params, "ablation")
    io.check_distinct([args.runs], [args.store, args.params])
    io.check_files_dir(args.out)
    io.check_output_files(args.results)
    io.reset_dir(args.runs, force=args.force)  # never mix jobs of two runs
    cmd = sweep_command(ablation, args.store, args.runs, pinned_overrides(params))
    log.info("ablation: %s", " ".join(cmd))
    t0 = time.perf_counter()
    env = os.environ | {"OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
    subprocess.run(cmd, check=True, env=env)
    wall = time.perf_counter() - t0
    jobs = load_jobs(args.runs)
    table = write_summary(jobs, args.out, png=False)
    comparisons = compare(jobs, list(ablation.get("compare") or []))
    io.write_json(
        args.out / "comparison.json",
        {"ablation": ablation["name"], "sweep_wall_s": wall, "comparisons": comparisons},
    )
    results_fragment(comparisons, table, ablation).write(args.results)
    log.info("ablation: %d jobs in %.0f s -> %s, %s", len(jobs), wall, args.out, args.results)
    return 0
