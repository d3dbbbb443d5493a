"""Collection shards as a Hydra multirun: one job per shard, through any Hydra launcher.

    python -m preempt.sim.collect_app -m +shard=0,1,2,3 +shards=4 +shard_dir=data/sim/shards
    python -m preempt.sim.collect_app -m hydra/launcher=joblib_local +shard=0,1 +shards=2
    python -m preempt.sim.collect_app -m hydra/launcher=slurm_cluster +shard=0,1,2,3 +shards=4
    preempt collect --merge data/sim/shards/*.parquet --out data/sim/raw

Each job composes the project's conf/ (so `sim.collect.*`, `seed` and any override
apply as in stage `collect`), runs every `shards`-th unit from `shard` on
`sim.collect.workers` processes and saves SHARD_DIR/shard-K-of-N.parquet. A unit's seed
depends only on (sim.collect.seed, experiment, unit index), so the merge is identical,
byte for byte, to a one-process `preempt collect`.
"""

from __future__ import annotations

import argparse
import logging
from pathlib import Path
from typing import Any

log = logging.getLogger(__name__)


def shard_path(shard_dir: Path, shard: int, shards: int) -> Path:
    """Where shard K of N goes (zero-padded: a glob lists them in order)."""
    return Path(shard_dir) / f"shard-{shard:03d}-of-{shards:03d}.parquet"


def run_shard(params: dict[str, Any], shard: int, shards: int, shard_dir: Path) -> Path:
    """Run shard `shard` of `shards` of the collection `params` describes; return its file."""
    from preempt.sim.collect import plan_units, run_units, save_shard
    from preempt.sim.collect_command import settings

    if not 0 <= shard < shards:
        raise ValueError(f"shard must be in [0, {shards}), got {shard}")
    args = argparse.Namespace(
        noise_mm=None,
        seed=None,
        attempts=None,
        episodes=None,
        policy="reactive",
        model=None,
    )
    cfg, seed, plan = settings(params, args)
    units = plan_units(plan)[shard::shards]
    results = run_units(cfg, units, seed, cfg.collect.workers, progress=False)
    path = shard_path(shard_dir, shard, shards)
    save_shard(results, path)
    log.info("shard %d/%d: %d units -> %s", shard, shards, len(units), path)
    return path


def _hydra_main() -> None:
    import hydra
    from omegaconf import DictConfig, OmegaConf

    @hydra.main(config_path="../../../conf", config_name="config", version_base=None)
    def main(cfg: DictConfig) -> None:
        from hydra.utils import to_absolute_path

        from preempt import log as plog

        plog.setup()
        params: dict[str, Any] = OmegaConf.to_container(cfg, resolve=True)  # type: ignore[assignment]
        shard = int(params.pop("shard", 0))
        shards = int(params.pop("shards", 1))
        shard_dir = Path(to_absolute_path(str(params.pop("shard_dir", "data/sim/shards"))))
        run_shard(params, shard, shards, shard_dir)

    main()


if __name__ == "__main__":
    _hydra_main()
