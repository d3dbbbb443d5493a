"""The Launcher plugin class Hydra instantiates; the work is in `_core` (which imports Ray)."""

from __future__ import annotations

from collections.abc import Sequence

from hydra.core.utils import JobReturn
from hydra.plugins.launcher import Launcher
from hydra.types import HydraContext, TaskFunction
from omegaconf import DictConfig


class RayLauncher(Launcher):
    """Runs each job of a sweep as one Ray task, on a local Ray or a cluster."""

    def __init__(self, ray: DictConfig) -> None:
        self.ray = ray
        self.config: DictConfig | None = None
        self.task_function: TaskFunction | None = None
        self.hydra_context: HydraContext | None = None

    def setup(
        self, *, hydra_context: HydraContext, task_function: TaskFunction, config: DictConfig
    ) -> None:
        self.config = config
        self.task_function = task_function
        self.hydra_context = hydra_context

    def launch(
        self, job_overrides: Sequence[Sequence[str]], initial_job_idx: int
    ) -> Sequence[JobReturn]:
        from hydra_plugins.preempt_ray_launcher import _core

        if self.config is None or self.task_function is None or self.hydra_context is None:
            raise RuntimeError("RayLauncher.launch before setup")
        return _core.launch(
            self.ray,
            self.config,
            self.hydra_context,
            self.task_function,
            job_overrides,
            initial_job_idx,
        )
