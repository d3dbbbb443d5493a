"""The launcher's structured config, `hydra/launcher=preempt_ray` in Hydra's ConfigStore.

The layout is hydra-ray-launcher's (`ray.init` -> `ray.init(**init)`, `ray.remote` ->
`.options(**remote)` of each job's task), so its documented configs carry over.
(No `from __future__ import annotations`: Hydra's plugin scanner runs this module before
it is in sys.modules, where dataclasses cannot resolve string annotations.)
"""

from dataclasses import dataclass, field
from typing import Any

from hydra.core.config_store import ConfigStore


@dataclass
class RayConf:
    """Keyword arguments for Ray, passed as they are.

    init: `ray.init` (address None starts a local Ray; "auto" joins the cluster this node
    belongs to; "ray://HEAD:10001" connects through Ray Client). Ignored when the driver
    is connected already. remote: the options of each job's task (num_cpus, num_gpus,
    memory, max_retries, resources, ...).
    """

    init: dict[str, Any] = field(default_factory=lambda: {"address": None})
    remote: dict[str, Any] = field(default_factory=dict)


@dataclass
class RayLauncherConf:
    """`hydra.launcher` when this launcher is selected."""

    _target_: str = "hydra_plugins.preempt_ray_launcher.ray_launcher.RayLauncher"
    ray: RayConf = field(default_factory=RayConf)


ConfigStore.instance().store(
    group="hydra/launcher",
    name="preempt_ray",
    node=RayLauncherConf,
    provider="preempt_ray_launcher",
)
