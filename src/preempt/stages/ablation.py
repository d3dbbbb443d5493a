"""Stage `ablation`: a Hydra sweep of the training over arms x seeds, then the table.

The grid is params `ablation` (conf/ablation/<name>.yaml): each arm is a config of
conf/ablation/arm/ (a model, a sampling, the arm's epoch budget from
`ablation.<sampling>`), each seed one job. One sweep runs them all

    python -m preempt.stages.train -m ablation=<name> +ablation/arm=A,B,... seed=0,1,... \\
        +store=<store> hydra.sweep.dir=<runs> [hydra/launcher=joblib_local]

(so the jobs compose conf/, like any sweep; `ablation.name` picks the budget), and
`preempt.training.aggregate` tabulates it into `--out` (summary.{csv,json,md}: mean ± SD
over seeds, including the downstream makespan of `preempt.analysis.downstream`). Each
`ablation.compare` entry is a paired comparison of two arms by seed
(`preempt.analysis.ablation`), written to comparison.json; the report stage's rows
`ablation_<id>_*` are `preempt.report.ablation`'s.

Example:
  preempt ablation --store data/store --params params.yaml --runs runs/ablation \\
      --out metrics/ablation
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

from preempt import config, io
from preempt.analysis.ablation import compare
from preempt.stages import add_paths
from preempt.training.aggregate import load_jobs, write_summary

log = logging.getLogger(__name__)

#: sections of params.yaml whose values are passed to every job (the jobs compose conf/,
#: so a `dvc exp run -S detect.threshold=...` reaches them only this way)
PINNED = ("ablation", "detect", "stats.time_source", "data.window", "data.sample_period_s")


#: the stage's outputs (flag -> help), after --store and --params
OUTPUTS = {
    "--runs": "Hydra sweep folder (replaced if preempt wrote it, or with --force)",
    "--out": "folder of summary.* and comparison.json",
}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_paths(parser, OUTPUTS)
    parser.add_argument("--force", action="store_true", help=io.FORCE_HELP)


def _value(v: Any) -> str:
    """A scalar as a Hydra override value."""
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
        walk(key, config.section(params, *key.split(".")))
    return out


def sweep_command(
    ablation: dict[str, Any], store: Path, runs: Path, pinned: list[str] | None = None
) -> list[str]:
    """The `python -m preempt.stages.train -m ...` command line of the grid."""
    arms = [str(a) for a in ablation["arms"]]
    seeds = [str(int(s)) for s in ablation["seeds"]]
    if not arms or not seeds:
        raise ValueError("params ablation: 'arms' and 'seeds' must not be empty")
    cmd = [
        sys.executable,
        "-m",
        "preempt.stages.train",
        "-m",
        f"ablation={ablation['name']}",
        "+ablation/arm=" + ",".join(arms),
        "seed=" + ",".join(seeds),
        f"+store={store.resolve()}",
        f"hydra.sweep.dir={runs.resolve()}",
        f"train.threads={int(ablation['threads'])}",
        *(pinned or []),
    ]
    n_jobs = int(ablation["n_jobs"])
    if n_jobs > 1:
        cmd += ["hydra/launcher=joblib_local", f"hydra.launcher.n_jobs={n_jobs}"]
    return cmd


def run(args: argparse.Namespace) -> int:
    params = config.load_params(args.params)
    ablation = config.section(params, "ablation")
    io.check_distinct([args.runs], [args.store, args.params])
    io.check_files_dir(args.out)
    io.reset_dir(args.runs, force=args.force)  # never mix jobs of two runs
    cmd = sweep_command(ablation, args.store, args.runs, pinned_overrides(params))
    log.info("ablation: %s", " ".join(cmd))
    t0 = time.perf_counter()
    env = os.environ | {"OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
    subprocess.run(cmd, check=True, env=env)
    wall = time.perf_counter() - t0
    jobs = load_jobs(args.runs)
    write_summary(jobs, args.out, png=False)
    comparisons = compare(jobs, list(ablation["compare"]))
    io.write_json(
        args.out / "comparison.json",
        {"ablation": ablation["name"], "sweep_wall_s": wall, "comparisons": comparisons},
    )
    log.info("ablation: %d jobs in %.0f s -> %s", len(jobs), wall, args.out)
    return 0
