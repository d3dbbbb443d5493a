"""Each zoo model's effective parameters: params.yaml, its conf/model config, its budget.

The zoo must not depend on params `model` or `train` (the `train` stage's choice, which
`dvc exp run -S model=...` or `-S train=ci` changes), so a model's config is composed
from conf/model/<name>.yaml (the zoo stages list that file as a dependency), with this
run's `seed` and `data.window`, the zoo's own base training `zoo.train`, and the budget
of params `zoo.budgets.<name>` (e.g. fewer epochs for the slow rivals) merged over
`model` and `train`.
"""

from __future__ import annotations

import copy
from typing import Any

from preempt import config


def merge(base: dict[str, Any], over: dict[str, Any]) -> dict[str, Any]:
    """`base` with `over` merged in recursively (a new dict; mappings merge, the rest replaces)."""
    out = copy.deepcopy(base)
    for key, value in (over or {}).items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = merge(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out


def model_params(params: dict[str, Any], name: str) -> dict[str, Any]:
    """params with `model` = conf/model/<name>, `train` = zoo.train and the zoo budget of
    `name` applied."""
    models = config.section(params, "zoo", "models")
    if name not in models:
        raise config.ConfigError(f"zoo.models has no {name!r}: one of {models}")
    window = int(params["data"]["window"])
    composed = config.compose(
        [f"model={name}", f"seed={int(params['seed'])}", f"data.window={window}"]
    )
    out = copy.deepcopy(params)
    out["model"] = composed["model"]
    out["train"] = copy.deepcopy(config.section(params, "zoo", "train"))
    budget = config.section(params, "zoo", "budgets").get(name) or {}  # none: no budget
    unknown = set(budget) - {"model", "train"}
    if unknown:
        raise config.ConfigError(f"zoo.budgets.{name}: only model/train keys, got {unknown}")
    return merge(out, budget)
