"""Collect simulated attempts with the behaviour tree, in the dataset's CSV layout.

Writes OUT/Twist-Training/ (`sim.collect.training_attempts` independent attempts under
the reactive policy) and, with --reactive-episodes > 0, OUT/Twist-Reactive-Verification/
(episodes: attempts until the first success), one CSV per attempt as in the public
dataset, plus OUT/collect.json (counts, failure rates, mean attempt times). Each attempt
draws lateral pose noise N(0, sim.lateral_sd) from the seed; `preempt validate OUT/...`
accepts the files.
"""

from __future__ import annotations

import argparse
import logging
from pathlib import Path

log = logging.getLogger(__name__)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", type=Path, required=True, help="folder for the CSV folders")
    parser.add_argument(
        "--params", type=Path, default=None, help="params.yaml (default: the project's)"
    )
    parser.add_argument("--attempts", type=int, default=None, help="override training attempts")
    parser.add_argument(
        "--reactive-episodes", type=int, default=None, help="override reactive episodes"
    )


def run(args: argparse.Namespace) -> int:
    import numpy as np

    from preempt import config, io
    from preempt.sim.collect import NeverDecides, collect_episodes, collect_training
    from preempt.sim.config import SimConfig

    params = config.load_params(args.params) if args.params else config.load_params()
    if "sim" not in params:
        raise SystemExit("params.yaml has no `sim` section: run `preempt compose-params`")
    cfg = SimConfig.from_mapping(params["sim"])
    seed = int(params.get("seed", 0))
    n_train = cfg.collect.training_attempts if args.attempts is None else args.attempts
    n_episodes = (
        cfg.collect.reactive_episodes if args.reactive_episodes is None else args.reactive_episodes
    )
    summary: dict[str, object] = {"seed": seed, "lateral_sd_m": cfg.lateral_sd}
    if n_train > 0:
        done = collect_training(cfg, args.out, n_train, seed=seed)
        labels = np.array([a.label for a in done])
        times = np.array([a.duration_s for a in done])
        summary["training"] = {
            "attempts": len(done),
            "successes": int(labels.sum()),
            "failure_rate": float(1 - labels.mean()),
            "mts_s": float(times[labels == 1].mean()) if labels.any() else None,
            "mtf_s": float(times[labels == 0].mean()) if (labels == 0).any() else None,
        }
    if n_episodes > 0:
        episodes = collect_episodes(
            cfg,
            args.out,
            n_episodes,
            NeverDecides(),
            "reactive",
            "Twist-Reactive-Verification",
            seed=seed + 1,
        )
        flat = [a for ep in episodes for a in ep]
        summary["reactive"] = {
            "episodes": len(episodes),
            "attempts": len(flat),
            "failure_rate": float(np.mean([1 - a.label for a in flat])),
            "makespan_mean_s": float(np.mean([sum(a.duration_s for a in ep) for ep in episodes])),
        }
    io.write_json(Path(args.out) / "collect.json", summary)
    log.info("collect: %s", summary)
    return 0
