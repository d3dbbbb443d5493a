"""Stage `collect`: simulated attempts of the behaviour tree, in the dataset's CSV layout.

Writes OUT/Twist-Training/ (`sim.collect.training_attempts` independent attempts under
the reactive policy) and OUT/Twist-Reactive-Verification/ (`sim.collect.reactive_episodes`
episodes: attempts until the first success), one CSV per attempt as in the public
dataset (folder names from `data.experiments`), plus the manifest OUT/collect.json
(configuration, seeds, one row per attempt with its file, offset and outcome, and a
summary: failure rate, MTS, MTF, makespans). `--policy preemptive --model M` runs the
episodes under the preemptive policy with that detector instead; they go to
Twist-Preemptive-Verification/ with the detector-output column. Training attempts are
always reactive (a preempted training attempt would have no outcome to learn). Each
attempt draws lateral pose noise N(0, sim.lateral_sd) from (seed, experiment, unit,
attempt); `preempt validate OUT/...` accepts the files.

Parallel: `--workers W` (default `sim.collect.workers`) runs units on W processes with
identical results. Clusters: `--shard K --shards N --shard-out FILE` runs every N-th unit
from K into a Parquet shard (what `python -m preempt.sim.collect_app -m shard=0,1,2,3`
does through a Hydra launcher); `--merge FILE... --out OUT` writes the dataset from
shards, identical to a one-process run.
"""

from __future__ import annotations

import argparse
import logging
import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

from preempt import io

if TYPE_CHECKING:
    from preempt.sim.config import SimConfig

log = logging.getLogger(__name__)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", type=Path, default=None, help="folder for the CSV folders")
    parser.add_argument(
        "--params", type=Path, default=None, help="params.yaml (default: the project's)"
    )
    parser.add_argument("--attempts", type=int, default=None, help="override training attempts")
    parser.add_argument(
        "--episodes",
        type=int,
        default=None,
        help="override the episodes (default: sim.collect.reactive_episodes under the "
        "reactive policy, sim.closed_loop.preemptive_episodes under the preemptive one)",
    )
    parser.add_argument(
        "--policy",
        choices=("reactive", "preemptive"),
        default="reactive",
        help="policy of the episodes (preemptive needs --model)",
    )
    parser.add_argument("--model", type=Path, default=None, help="detector model.pt or .npz")
    parser.add_argument("--seed", type=int, default=None, help="override sim.collect.seed")
    parser.add_argument("--noise-mm", type=float, default=None, help="override lateral noise SD")
    parser.add_argument("--workers", type=int, default=None, help="override sim.collect.workers")
    parser.add_argument("--shard", type=int, default=None, help="run only shard K of --shards")
    parser.add_argument("--shards", type=int, default=1, help="number of shards")
    parser.add_argument("--shard-out", type=Path, default=None, help="Parquet file of a shard")
    parser.add_argument("--merge", type=Path, nargs="+", default=None, help="shard files")
    parser.add_argument(
        "--summary", type=Path, default=None, help="also write the summary JSON here (metrics)"
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument("--force", action="store_true", help=io.FORCE_HELP)


def settings(params: dict[str, Any], args: argparse.Namespace) -> tuple[Any, int, dict[str, Any]]:
    """(SimConfig, base seed, plan {experiment: (count, policy, episode?)}) from params + args."""
    from dataclasses import replace

    from preempt.sim.config import SimConfig

    if "sim" not in params:
        raise SystemExit("params.yaml has no `sim` section: run `preempt compose-params`")
    cfg = SimConfig.from_mapping(params["sim"])
    if args.noise_mm is not None:
        cfg = replace(cfg, lateral_sd=args.noise_mm * 1e-3)
    col = cfg.collect
    seed = col.seed if args.seed is None else args.seed
    n_train = col.training_attempts if args.attempts is None else args.attempts
    policy = args.policy
    if policy == "preemptive" and args.model is None:
        raise SystemExit("--policy preemptive needs --model (a trained detector)")
    default = col.reactive_episodes if policy == "reactive" else cfg.closed_loop.preemptive_episodes
    n_episodes = default if args.episodes is None else args.episodes
    plan: dict[str, Any] = {}
    if n_train > 0:
        plan["training"] = (n_train, "reactive", False)
    if n_episodes > 0:
        plan[policy] = (n_episodes, policy, True)  # experiment key = its policy
    return cfg, int(seed), plan


def argument_problem(args: argparse.Namespace) -> str | None:
    """What is wrong with the arguments alone (None: nothing), found before any simulation."""
    for name in ("attempts", "episodes"):
        value = getattr(args, name)
        if value is not None and value < 0:
            return f"--{name} must be >= 0, got {value}"
    if args.workers is not None and args.workers < 1:
        return f"--workers must be >= 1, got {args.workers}"
    if args.noise_mm is not None and not (math.isfinite(args.noise_mm) and args.noise_mm >= 0):
        return f"--noise-mm must be a finite SD >= 0, got {args.noise_mm}"
    if args.policy == "preemptive" and args.model is None:
        return "--policy preemptive needs --model (a trained detector)"
    if args.model is not None and not args.model.is_file():
        return f"--model {args.model}: no such file"
    for path in args.merge or []:
        if not path.is_file():
            return f"--merge {path}: no such file"
    if args.shard is not None:
        if args.shards < 1 or not 0 <= args.shard < args.shards:
            return f"--shard must be in [0, --shards={args.shards}), got {args.shard}"
        if args.merge is not None:
            return "--shard and --merge exclude each other"
        if args.shard_out is None:
            return "--shard needs --shard-out FILE"
    elif args.out is None:
        return "--out is required (except with --shard)"
    return None


def run(args: argparse.Namespace) -> int:
    from preempt import config

    params = config.load_params(args.params) if args.params else config.load_params()
    problem = argument_problem(args)
    if problem is None:
        cfg, seed, plan = settings(params, args)
        workers = cfg.collect.workers if args.workers is None else args.workers
        if workers < 1:
            problem = f"sim.collect.workers must be >= 1, got {workers}"
        elif not plan and args.merge is None:
            problem = "nothing to simulate: --attempts and --episodes are both 0"
    if problem is not None:
        log.error("collect: %s", problem)
        return 2
    out = None if args.shard is not None else args.out
    io.check_output_files(args.summary, args.shard_out)
    with io.output_dirs(out, force=args.force):  # refused before, not after, the simulation
        return _collect(args, params, cfg, seed, plan, workers)


def _collect(
    args: argparse.Namespace,
    params: dict[str, Any],
    cfg: SimConfig,
    seed: int,
    plan: dict[str, Any],
    workers: int,
) -> int:
    """Simulate (or merge shards), then write the shard file or the dataset folder."""
    from preempt.sim.collect import (
        dataset_folders,
        load_shards,
        plan_units,
        run_units,
        save_shard,
        write_collection,
    )

    folders = dataset_folders(params)
    factory = None
    if args.model is not None:
        from preempt.detect.scorer import load_scorer
        from preempt.sim.closed_loop import DetectorFactory

        # a bad model file is refused here, once (ModelFileError, a UserError): a pool
        # worker failing to load it in its initializer would be restarted without end
        load_scorer(args.model)
        factory = DetectorFactory.from_params(args.model, params)
    if args.merge is not None:
        results = load_shards(args.merge)
    else:
        units = plan_units(plan)
        if args.shard is not None:
            units = units[args.shard :: args.shards]
        results = run_units(cfg, units, seed, workers, factory, progress=not args.no_progress)
        if args.shard is not None:
            save_shard(results, args.shard_out)
            log.info(
                "shard %d/%d: %d units -> %s", args.shard, args.shards, len(units), args.shard_out
            )
            return 0
    summary = write_collection(
        args.out, results, folders, seed=seed, cfg=cfg, plan=plan, merged_shards=args.merge
    )
    if args.summary is not None:
        io.write_json(args.summary, {"seed": seed, "lateral_sd_m": cfg.lateral_sd, **summary})
    for key, entry in summary.items():
        log.info("collect %s: %s", key, entry)
    return 0
