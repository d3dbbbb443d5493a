"""Stage `ablation`: the training ablation's fits, one Hydra sweep over arms x seeds.

The grid is params `ablation` (conf/ablation/<name>.yaml): each arm is a config of
conf/ablation/arm/ (a model, a sampling, the arm's epoch budget from
`ablation.<sampling>`), each seed one job. One sweep runs them all

    python -m preempt.stages.train -m ablation=<name> +ablation/arm=A,B,... seed=0,1,... \\
        +store=<store> hydra.sweep.dir=<runs> [hydra/launcher=joblib_local]

(so the jobs compose conf/, like any sweep; `ablation.name` picks the budget). The sweep
runs in --work-dir (Hydra's job folders: checkpoints, logs, its configs with this
machine's paths); when it has finished, each job's deterministic part goes to its folder
of --runs, written at once: model/ (model.pt, detector.onnx), metrics.json (the fit's own
numbers, its exported files named under --runs), val_attempts.json (the attempts it was
selected on) and .hydra/overrides.yaml (the job's configuration, without the run's
paths). It only fits (decision 0040): stage `ablation_eval` runs the paper's rule on
every job's exported model and tabulates and compares the arms; the seconds (the
sweep's and each job's fit) go to --timings.

Example:
  preempt ablation --store data/store --params params.yaml --runs models/ablation \\
      --work-dir models/.work/ablation --timings metrics/timings/ablation.json
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import yaml

from preempt import config, io, readers, timings
from preempt.errors import UserError
from preempt.stages import add_paths

log = logging.getLogger(__name__)

#: sections of params.yaml whose values are passed to every job (the jobs compose conf/,
#: so a `dvc exp run -S ablation.max_attempts=...` reaches them only this way)
PINNED = ("ablation", "data.window")


#: the stage's outputs (flag -> help), after --store and --params
OUTPUTS = {
    "--runs": "each job's export (replaced if preempt wrote it, or with --force)",
    "--work-dir": "the Hydra sweep folder (job logs and checkpoints; replaced each run)",
}

#: a job's files that go to --runs as they are (metrics.json is rewritten)
JOB_FILES = ("val_attempts.json",)
#: a job's Hydra overrides that name this run's paths, not the job's configuration
RUN_OVERRIDES = ("+store=", "+timings=")
#: a job's metrics and overrides files are a few kB; anything far larger is not one
JOB_FILE_MAX_BYTES = 1 << 20


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_paths(parser, OUTPUTS)
    parser.add_argument("--timings", type=Path, help=timings.HELP)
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


def job_seconds(folder: Path) -> dict[str, Any]:
    """Each job's recorded seconds in `folder` (`+timings=`), by job number."""
    records = sorted(folder.glob("*.json"), key=lambda f: int(f.stem))
    return {f.stem: json.loads(f.read_text())["seconds"] for f in records}


def _job_overrides(job: Path) -> list[str]:
    """The job's Hydra overrides but those naming this run's paths."""
    path = job / ".hydra" / "overrides.yaml"
    text = readers.read_text(path, "Hydra overrides", JOB_FILE_MAX_BYTES)
    readers.check_yaml_events(text, str(path), yaml.SafeLoader)  # bounded nesting, aliases
    listed = yaml.safe_load(text) or []
    if not isinstance(listed, list):
        raise UserError(f"{path}: not a Hydra overrides list; re-run the ablation")
    return [str(o) for o in listed if not str(o).startswith(RUN_OVERRIDES)]


def _export_job(job: Path, dest: Path, named: Path) -> None:
    """`job`'s deterministic files into `dest`; its metrics name the files as `named`/."""
    shutil.copytree(job / "model", dest / "model")
    metrics = readers.load_json_object(job / "metrics.json", "job metrics", JOB_FILE_MAX_BYTES)
    exported = metrics.get("exported")
    if isinstance(exported, list):
        metrics["exported"] = [str(named / "model" / Path(str(p)).name) for p in exported]
    io.write_json(dest / "metrics.json", metrics)
    for name in JOB_FILES:
        shutil.copyfile(job / name, dest / name)
    (dest / ".hydra").mkdir()
    text = yaml.safe_dump(_job_overrides(job), default_flow_style=False)
    (dest / ".hydra" / "overrides.yaml").write_text(text)


def export_jobs(sweep: Path, runs: Path, *, force: bool = False) -> list[str]:
    """Every finished job of `sweep` (a folder with metrics.json) into `runs`, at once."""
    jobs = sorted((p for p in sweep.iterdir() if (p / "metrics.json").is_file()),
                  key=lambda p: (len(p.name), p.name))  # fmt: skip
    with io.atomic_dir(runs, force=force) as tmp:
        for job in jobs:
            _export_job(job, tmp / job.name, runs / job.name)
    return [job.name for job in jobs]


def run(args: argparse.Namespace) -> int:
    params = config.load_params(args.params)
    ablation = config.section(params, "ablation")
    io.check_distinct([args.runs, args.work_dir], [args.store, args.params])
    io.check_output_dir(args.runs, force=args.force)  # refused before the sweep, not after
    io.reset_dir(args.work_dir, force=args.force)  # never mix jobs of two runs
    cmd = sweep_command(ablation, args.store, args.work_dir, pinned_overrides(params))
    env = os.environ | {"OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
    with tempfile.TemporaryDirectory(prefix="ablation-timings-") as jobs:
        if args.timings is not None:
            cmd.append(f"+timings={jobs}")
        log.info("ablation: %s", " ".join(cmd))
        t0 = time.perf_counter()
        subprocess.run(cmd, check=True, env=env)
        wall = time.perf_counter() - t0
        if args.timings is not None:
            seconds = {"total": wall, "jobs": job_seconds(Path(jobs))}
            timings.record(args.timings, "ablation", seconds)
    exported = export_jobs(args.work_dir, args.runs, force=args.force)
    log.info("ablation: the sweep took %.0f s; %d jobs -> %s", wall, len(exported), args.runs)
    return 0
