"""Stage `collect`: simulated attempts of the behaviour tree, in the dataset's CSV layout.

Writes OUT/Twist-Training/ (`sim.collect.training_attempts` independent attempts under
the reactive policy) and OUT/Twist-Reactive-Verification/ (`sim.collect.reactive_episodes`
episodes: attempts until the first success), one CSV per attempt as in the public
dataset (folder names from `data.experiments`), plus the manifest OUT/collect.json
(configuration, seeds, one row per attempt with its file, offset and outcome, and a
summary: failure rate, MTS, MTF, makespans); --summary also writes that summary as a
metrics JSON. `--policy preemptive --model M` runs the episodes under the preemptive
policy with that detector instead; they go to Twist-Preemptive-Verification/ with the
detector-output column. Training attempts are always reactive (a preempted training
attempt would have no outcome to learn). Each attempt draws lateral pose noise
N(0, sim.lateral_sd) from (seed, experiment, unit, attempt); `preempt validate OUT/...`
accepts the files.

Parallel: `--workers W` (default `sim.collect.workers`) runs units on W processes with
identical results. Clusters: `--shard K --shards N --shard-out FILE` runs every N-th unit
from K into a Parquet shard; `--merge FILE... --out OUT` writes the dataset from shards,
identical to a one-process run. The same shards as a Hydra multirun, one job per shard
through any Hydra launcher (each job composes conf/ as DVC does, overrides included):

    python -m preempt.stages.collect -m +shard=0,1,2,3 +shards=4 +shard_dir=data/sim/shards
    python -m preempt.stages.collect -m hydra/launcher=joblib_local +shard=0,1 +shards=2 \\
        +shard_dir=data/sim/shards
    preempt collect --params params.yaml --merge data/sim/shards/*.parquet --out data/sim/raw

Example:
  preempt collect --params params.yaml --out data/sim/raw --summary metrics/sim/collect.json
"""

from __future__ import annotations

import argparse
import logging
import math
from dataclasses import replace
from pathlib import Path
from typing import Any

import hydra
from hydra.utils import to_absolute_path
from omegaconf import DictConfig, OmegaConf

from preempt import config, io, schema
from preempt import log as plog
from preempt.detect.scorer import load_scorer
from preempt.errors import UserError
from preempt.sim import collect
from preempt.sim.config import SimConfig
from preempt.sim.detector import DetectorFactory
from preempt.stages.arguments import SEED, SEED_RANGE

log = logging.getLogger(__name__)

#: the Hydra multirun's own keys (`+shard=K +shards=N +shard_dir=DIR`), all required
SHARD_KEYS = ("shard", "shards", "shard_dir")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--params", type=Path, required=True, help="params.yaml")
    parser.add_argument(
        "--out", type=Path, default=None, help="folder for the CSV folders (all but --shard)"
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
    parser.add_argument(
        "--seed", type=SEED, default=None, help=f"override sim.collect.seed, {SEED_RANGE}"
    )
    parser.add_argument("--noise-mm", type=float, default=None, help="override lateral noise SD")
    parser.add_argument("--workers", type=int, default=None, help="override sim.collect.workers")
    parser.add_argument("--shard", type=int, default=None, help="run only shard K of --shards")
    parser.add_argument("--shards", type=int, default=1, help="number of shards")
    parser.add_argument("--shard-out", type=Path, default=None, help="Parquet file of a shard")
    parser.add_argument("--merge", type=Path, nargs="+", default=None, help="shard files")
    parser.add_argument(
        "--summary", type=Path, default=None, help="also write the summary JSON here (metrics)"
    )
    parser.add_argument(
        "--no-progress",
        action="store_true",
        help="no progress (a bar on a terminal, else a log line every 30 s)",
    )
    parser.add_argument("--force", action="store_true", help=io.FORCE_HELP)


def settings(
    params: dict[str, Any], args: argparse.Namespace
) -> tuple[SimConfig, int, dict[str, Any]]:
    """(SimConfig, base seed, plan {experiment: (count, policy, episode?)}) from params + args."""
    cfg = SimConfig.from_mapping(params["sim"])
    if args.noise_mm is not None:
        cfg = replace(cfg, lateral_sd=args.noise_mm * 1e-3)
    seed = cfg.collect.seed if args.seed is None else args.seed
    plan = collect.collection_plan(cfg, args.attempts, args.episodes, args.policy)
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
    params = config.load_params(args.params)
    problem = argument_problem(args)
    if problem is None:
        cfg, seed, plan = settings(params, args)
        workers = cfg.collect.workers if args.workers is None else args.workers
        if not plan and args.merge is None:
            problem = "nothing to simulate: --attempts and --episodes are both 0"
    if problem is not None:
        raise UserError(f"collect: {problem}")
    out = None if args.shard is not None else args.out
    io.check_output_files(args.summary, args.shard_out)
    with io.output_dirs(out, force=args.force):  # refused before, not after, the simulation
        return _collect(args, params, cfg, seed, plan, workers)


def _detector(model: Path | None, params: dict[str, Any]) -> DetectorFactory | None:
    """The episodes' classifier: None (never decides), or the detector of `model`."""
    if model is None:
        return None
    # a bad model file is refused here, once (ModelFileError, a UserError): a pool
    # worker failing to load it in its initializer would be restarted without end
    load_scorer(model)
    return DetectorFactory.from_params(model, params)


def _collect(
    args: argparse.Namespace,
    params: dict[str, Any],
    cfg: SimConfig,
    seed: int,
    plan: dict[str, Any],
    workers: int,
) -> int:
    """Simulate (or merge shards), then write the shard file or the dataset folder."""
    folders = collect.dataset_folders(params)
    factory = _detector(args.model, params)
    progress = not args.no_progress
    if args.merge is not None:
        log.info("collect: merging %d shard file(s) into %s", len(args.merge), args.out)
    else:
        whole = "plan" if args.shard is None else f"shard {args.shard} of {args.shards} of"
        log.info("collect %s: %s; %d worker(s), seed %d", whole, plan_text(plan), workers, seed)
    if args.shard is not None:
        shard = (args.shard, args.shards)
        collect.collect_shard(cfg, plan, seed, shard, args.shard_out, workers, factory, progress)
        return 0
    if args.merge is not None:
        results = collect.load_shards(args.merge)
    else:
        units = collect.plan_units(plan)
        results = collect.run_units(cfg, units, seed, workers, factory, progress=progress)
    summary = collect.write_collection(
        args.out, results, folders, seed=seed, cfg=cfg, plan=plan, merged_shards=args.merge
    )
    if args.summary is not None:
        io.write_json(args.summary, {"seed": seed, "lateral_sd_m": cfg.lateral_sd, **summary})
    for key, entry in summary.items():
        log.info("collect %s: %s", key, entry)
    return 0


def plan_text(plan: dict[str, tuple[int, str, bool]]) -> str:
    """The plan in words: 'training 250 attempts (reactive), reactive 120 episodes (reactive)'."""
    return ", ".join(
        f"{key} {n} {'episodes' if episode else 'attempts'} ({policy})"
        for key, (n, policy, episode) in plan.items()
    )


# --- the Hydra multirun: one job per shard ---------------------------------------------
def shard_path(shard_dir: Path, shard: int, shards: int) -> Path:
    """Where shard K of N goes (zero-padded: a glob lists them in order)."""
    return Path(shard_dir) / f"shard-{shard:03d}-of-{shards:03d}.parquet"


def run_shard(params: dict[str, Any], shard: int, shards: int, shard_dir: Path) -> Path:
    """Run shard `shard` of `shards` of the collection `params` describes; return its file.

    A unit's seed depends only on (sim.collect.seed, experiment, unit index), so the
    merge of all shards is identical, byte for byte, to a one-process `preempt collect`.
    """
    cfg = SimConfig.from_mapping(params["sim"])
    path = shard_path(shard_dir, shard, shards)
    plan = collect.collection_plan(cfg)
    log.info("collect shard %d of %d of: %s", shard, shards, plan_text(plan))
    collect.collect_shard(cfg, plan, cfg.collect.seed, (shard, shards), path, cfg.collect.workers)
    return path


@hydra.main(config_path="../../../conf", config_name="config", version_base=None)
def shards_main(cfg: DictConfig) -> None:
    """One Hydra job: compose conf/ (+ overrides), run shard `+shard` of `+shards`."""
    plog.setup()
    params: dict[str, Any] = OmegaConf.to_container(cfg, resolve=True)  # type: ignore[assignment]
    missing = [key for key in SHARD_KEYS if key not in params]
    if missing:
        raise UserError(f"collect: give +{missing[0]}= (+shard=K +shards=N +shard_dir=DIR)")
    shard, shards, shard_dir = (params.pop(key) for key in SHARD_KEYS)
    schema.validate(params, "conf/")
    run_shard(params, int(shard), int(shards), Path(to_absolute_path(str(shard_dir))))


if __name__ == "__main__":
    shards_main()
