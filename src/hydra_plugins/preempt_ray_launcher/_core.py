"""Submit a sweep's jobs as Ray tasks and collect their JobReturns, in job order.

Each job's config is composed here, on the driver (only the driver needs conf/), with the
sweep folder made absolute; the task then runs Hydra's own `run_job` on the worker, as
the basic and joblib launchers do in their processes, so a job writes the same files and
returns the same value whichever of them ran it.
"""

from __future__ import annotations

import contextlib
import logging
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import ray
from hydra.core.hydra_config import HydraConfig
from hydra.core.singleton import Singleton
from hydra.core.utils import JobReturn, configure_log, filter_overrides, run_job, setup_globals
from hydra.types import HydraContext, TaskFunction
from omegaconf import DictConfig, OmegaConf, open_dict

log = logging.getLogger(__name__)


def connect(init: DictConfig) -> None:
    """`ray.init(**init)`, null entries left out, unless this process is connected already.

    (Left out, `address: null` is Ray's own default and `num_cpus: null` lets one config
    serve a new local Ray and a cluster, which refuses num_cpus.)
    """
    if ray.is_initialized():
        log.info("Ray: already connected; hydra.launcher.ray.init is not used")
        return
    kwargs = {k: v for k, v in to_dict(init).items() if v is not None}
    ray.init(**kwargs)
    log.info("Ray: connected, %s", ray.cluster_resources())


def to_dict(node: DictConfig) -> dict[str, Any]:
    """A config node as plain keyword arguments."""
    out: dict[str, Any] = OmegaConf.to_container(node, resolve=True)  # type: ignore[assignment]
    return out


def job_config(
    hydra_context: HydraContext,
    config: DictConfig,
    overrides: Sequence[str],
    idx: int,
    sweep_dir: Path,
) -> DictConfig:
    """Job `idx`'s composed config, as the joblib launcher builds it, its folder absolute."""
    sweep_config = hydra_context.config_loader.load_sweep_config(config, list(overrides))
    with open_dict(sweep_config):
        sweep_config.hydra.job.id = f"{sweep_config.hydra.job.name}_{idx}"
        sweep_config.hydra.job.num = idx
        sweep_config.hydra.sweep.dir = str(sweep_dir)
    return sweep_config


def run_remote(
    config: DictConfig,
    hydra_context: HydraContext,
    task_function: TaskFunction,
    singleton_state: dict[Any, Any],
) -> JobReturn:
    """The task: Hydra's `run_job` in the driver's working folder when this node has it.

    (On the driver's machine or a shared file system a job then sees the paths the local
    launchers would give it; elsewhere it runs where Ray put it, e.g. a runtime_env
    working_dir.)
    """
    setup_globals()
    Singleton.set_state(singleton_state)
    HydraConfig.instance().set_config(config)
    cwd = Path(str(config.hydra.runtime.cwd))
    with contextlib.chdir(cwd) if cwd.is_dir() else contextlib.nullcontext():
        return run_job(
            hydra_context=hydra_context,
            config=config,
            task_function=task_function,
            job_dir_key="hydra.sweep.dir",
            job_subdir_key="hydra.sweep.subdir",
        )


def gather(refs: list[ray.ObjectRef]) -> list[JobReturn]:
    """The tasks' results in submission order, with a log line as each job finishes."""
    t0 = time.perf_counter()
    pending = list(refs)
    while pending:
        _, pending = ray.wait(pending, num_returns=1)
        done = len(refs) - len(pending)
        elapsed = time.perf_counter() - t0
        eta = elapsed / done * len(pending)
        log.info("Ray: %d of %d jobs done, %.0f s, ETA %.0f s", done, len(refs), elapsed, eta)
    return list(ray.get(refs))


def launch(
    ray_cfg: DictConfig,
    config: DictConfig,
    hydra_context: HydraContext,
    task_function: TaskFunction,
    job_overrides: Sequence[Sequence[str]],
    initial_job_idx: int,
) -> Sequence[JobReturn]:
    """Run the jobs of one batch of the sweep on Ray (`hydra.launcher.ray`)."""
    setup_globals()
    configure_log(config.hydra.hydra_logging, config.hydra.verbose)
    sweep_dir = Path(str(config.hydra.sweep.dir)).absolute()
    sweep_dir.mkdir(parents=True, exist_ok=True)
    connect(ray_cfg.init)
    task = ray.remote(run_remote).options(**to_dict(ray_cfg.remote))
    log.info("Ray: launching %d jobs, sweep output dir: %s", len(job_overrides), sweep_dir)
    state = Singleton.get_state()
    refs = []
    for idx, overrides in enumerate(job_overrides, start=initial_job_idx):
        log.info("\t#%d : %s", idx, " ".join(filter_overrides(overrides)))
        cfg = job_config(hydra_context, config, overrides, idx, sweep_dir)
        refs.append(task.remote(cfg, hydra_context, task_function, state))
    return gather(refs)
