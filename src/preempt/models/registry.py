"""The classes a model or optimizer config may name, and the arguments each may be given.

Why it exists: `model.pt` carries its model config, and Hydra's `instantiate` on it would
build any nested `_target_`, follow attribute paths (`preempt.models.fcn.torch.load`) and
honour `_args_`, `_partial_` and `_recursive_`, so a model file could run code. Nothing is
instantiated here: `build_net` and `build_optimizer` look the `_target_` up in exact
maps, check every other key against that class's schema (plain ints, floats, bools and
lists of ints, each in a range; a bool is not an int) and call the class directly. A
config composed from conf/ takes the same path as one read from a file, so training and
loading build the same network from the same arguments. Ranges and a parameter ceiling
(counted on the meta device, RNG untouched) keep a file from making a loader allocate
gigabytes before its weights are even checked.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Mapping
from typing import Any

import torch

from preempt.models import rocket
from preempt.models.arguments import (
    CHANNELS,
    WINDOW,
    ModelConfigError,
    Param,
    check_arguments,
    one_line,
    show,
)
from preempt.models.fcn import DilatedFCN
from preempt.models.recurrent import GRUClassifier
from preempt.models.transformer import PatchTransformer

__all__ = [
    "MAX_PARAMETERS",
    "NETS",
    "OPTIMIZERS",
    "ModelConfigError",
    "build_net",
    "build_optimizer",
]

#: the most trainable parameters a configured network may have (the paper's FCN: 63,992)
MAX_PARAMETERS = 10_000_000
TARGET = "_target_"


_WIDTH = Param(int, 1, 4096)
_DEPTH = Param(int, 1, 16)
_DROPOUT = Param(float, 0.0, 1.0)
_SPAN = Param(int, 1, 1024)
_NONNEGATIVE = Param(float)

#: `_target_` -> (class, allowed constructor arguments); the names conf/model uses
NETS: dict[str, tuple[type, dict[str, Param]]] = {
    "preempt.models.fcn.DilatedFCN": (
        DilatedFCN,
        {
            "in_channels": CHANNELS,
            "window": WINDOW,
            "filters": Param(int, 1, 1024, many=True),
            "kernels": Param(int, 1, 1024, many=True),
            "dilations": Param(int, 1, 1024, many=True),
            "pool": _SPAN,
            "hidden": _WIDTH,
            "dropout": _DROPOUT,
        },
    ),
    "preempt.models.recurrent.GRUClassifier": (
        GRUClassifier,
        {
            "in_channels": CHANNELS,
            "window": WINDOW,
            "hidden": _WIDTH,
            "layers": _DEPTH,
            "dropout": _DROPOUT,
        },
    ),
    "preempt.models.transformer.PatchTransformer": (
        PatchTransformer,
        {
            "in_channels": CHANNELS,
            "window": WINDOW,
            "patch": _SPAN,
            "d_model": _WIDTH,
            "heads": Param(int, 1, 64),
            "layers": _DEPTH,
            "ff": Param(int, 1, 16384),
            "dropout": _DROPOUT,
        },
    ),
    "preempt.models.rocket.MiniRocketWindows": (rocket.MiniRocketWindows, rocket.ARGUMENTS),
}

#: `_target_` -> (optimizer class, allowed arguments); built as a partial of the params
OPTIMIZERS: dict[str, tuple[Callable[..., Any], dict[str, Param]]] = {
    "torch.optim.SGD": (
        torch.optim.SGD,
        {
            "lr": _NONNEGATIVE,
            "momentum": _NONNEGATIVE,
            "dampening": _NONNEGATIVE,
            "weight_decay": _NONNEGATIVE,
            "nesterov": Param(bool),
        },
    ),
    "torch.optim.Adam": (
        torch.optim.Adam,
        {
            "lr": _NONNEGATIVE,
            "eps": _NONNEGATIVE,
            "weight_decay": _NONNEGATIVE,
            "amsgrad": Param(bool),
        },
    ),
}


def _resolve(
    cfg: Any, table: Mapping[str, tuple[Any, dict[str, Param]]], where: str, also: tuple[str, ...]
) -> tuple[str, Any, dict[str, Any]]:
    """(target, class, checked kwargs) of a `_target_` config; `also`: keys handled by the
    caller (e.g. `_partial_`), left out of the kwargs."""
    if not isinstance(cfg, Mapping):
        raise ModelConfigError(f"{where} = {show(cfg)}: a mapping with {TARGET} expected")
    target = cfg.get(TARGET)
    if not isinstance(target, str) or target not in table:
        raise ModelConfigError(f"{where}.{TARGET} = {show(target)}: not one of {', '.join(table)}")
    cls, schema = table[target]
    rest = {k: v for k, v in cfg.items() if k != TARGET and k not in also}
    return target, cls, check_arguments(schema, rest, where, target)


def _construct(cls: Any, kwargs: dict[str, Any], where: str, target: str) -> Any:
    try:
        return cls(**kwargs)
    except (ValueError, TypeError, RuntimeError, AssertionError) as err:
        raise ModelConfigError(
            f"{where}: {target} refuses these arguments ({one_line(err)})"
        ) from err


def build_net(net: Mapping[str, Any], where: str = "model.net") -> Any:
    """The registered model `net` names, built from its checked arguments (no Hydra).

    A torch network is first built on the meta device (no memory, RNG state restored) to
    count its parameters, so the real construction draws exactly the initial weights a
    direct call of the class after the caller's seeding draws."""
    target, cls, kwargs = _resolve(net, NETS, where, ())
    if issubclass(cls, torch.nn.Module):
        with torch.random.fork_rng(devices=[]), torch.device("meta"):
            probe = _construct(cls, kwargs, where, target)
        n = sum(p.numel() for p in probe.parameters())
        if n > MAX_PARAMETERS:
            raise ModelConfigError(
                f"{where}: {target} with these arguments has {n:,} parameters "
                f"(at most {MAX_PARAMETERS:,})"
            )
    return _construct(cls, kwargs, where, target)


def build_optimizer(cfg: Mapping[str, Any], where: str = "model.optimizer") -> Any:
    """`functools.partial(optimizer class, **checked arguments)`: what conf/model's
    `_partial_: true` optimizer configs gave through Hydra, called later on the model's
    parameters."""
    _, cls, kwargs = _resolve(cfg, OPTIMIZERS, where, ("_partial_",))
    if cfg.get("_partial_") is not True:
        raise ModelConfigError(
            f"{where}._partial_ = {show(cfg.get('_partial_'))}: must be true (the optimizer "
            "is built once the model's parameters exist)"
        )
    return functools.partial(cls, **kwargs)
