"""A Hydra launcher that runs each job of a multirun as a Ray task (`hydra/launcher=ray`).

Ours rather than hydra-ray-launcher: that plugin pins cloudpickle<3, which this
environment cannot take (docs/decisions/0032-own-ray-launcher.md). Hydra finds it through
the `hydra_plugins` namespace package; importing it never imports Ray (only `_core` does,
when a multirun selects it), so every other Hydra app starts as fast as before.
"""
