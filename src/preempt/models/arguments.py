"""The plain arguments a model config may hold, checked one by one (no Hydra).

A config read from a model file is data: every value must be of the plain type its
parameter's schema names (int, float, bool or a list of ints; a bool is not an int, a
string is no number), finite and in range, and keys starting with `_` (Hydra's
`_target_` aside, which `preempt.models.registry` resolves) are refused outright. Every
refusal is one `ModelConfigError` line naming the key. Kept apart from the registry so
that `preempt.models.rocket` can check its `.npz` header with it without a cycle.
"""

from __future__ import annotations

import math
import reprlib
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from preempt.errors import UserError

#: the most entries a list argument may have (one per convolution layer)
MAX_LIST = 16


class ModelConfigError(UserError, ValueError):
    """A model or optimizer config names a class or an argument outside the registry."""


@dataclass(frozen=True)
class Param:
    """One constructor argument: its plain type (int, float or bool), its closed range,
    and whether it is a list of 1..MAX_LIST such values."""

    kind: type
    lo: float = 0.0
    hi: float = math.inf
    many: bool = False

    def describe(self) -> str:
        if self.kind is bool:
            return "true or false"
        noun = "int" if self.kind is int else "float"
        lo, hi = _num(self.lo), _num(self.hi)
        limits = f" in [{lo}, {hi}]" if math.isfinite(self.hi) else f" >= {lo}"
        if self.many:
            return f"a list of 1 to {MAX_LIST} {noun}s{limits}"
        return f"{'an' if noun == 'int' else 'a'} {noun}{limits}"

    def accepts(self, value: Any) -> bool:
        """Whether `value` is of the plain type and in range (lists: every entry)."""
        if self.many:
            return (
                isinstance(value, list | tuple)
                and 1 <= len(value) <= MAX_LIST
                and all(self._scalar(v) for v in value)
            )
        return self._scalar(value)

    def _scalar(self, value: Any) -> bool:
        if self.kind is bool or isinstance(value, bool):
            return self.kind is bool and isinstance(value, bool)
        if not isinstance(value, int if self.kind is int else int | float):
            return False
        if isinstance(value, float) and not math.isfinite(value):
            return False
        return self.lo <= value <= self.hi

    def convert(self, value: Any) -> Any:
        """The accepted value as the constructor gets it (lists as lists, floats as float)."""
        if self.many:
            return list(value)
        return float(value) if self.kind is float else value


def _num(x: float) -> str:
    return str(int(x)) if math.isfinite(x) and float(x).is_integer() else str(x)


#: what every window classifier takes: the F/T channels and the window length (samples)
CHANNELS = Param(int, 1, 64)
WINDOW = Param(int, 1, 10_000)


def one_line(err: BaseException, limit: int = 240) -> str:
    """An exception's message on one line, cut at `limit`; of torch's weights-only refusal
    only the line naming the refused global (the rest advises loading it unsafely)."""
    lines = [line.strip() for line in str(err).splitlines() if line.strip()]
    named = [line for line in lines if "GLOBAL" in line]
    text = named[0] if named else " ".join(lines) or type(err).__name__
    return text if len(text) <= limit else text[: limit - 3] + "..."


#: how values read from a file are shown in errors: short, but class paths in full
_REPR = reprlib.Repr()
_REPR.maxstring = _REPR.maxother = 100


def show(value: Any) -> str:
    """A short one-line repr of a value read from a file."""
    return " ".join(_REPR.repr(value).split())


def _at(where: str, key: Any) -> str:
    """`where.key`, or `where[repr]` for a key that is no short name."""
    if isinstance(key, str) and key.isidentifier() and len(key) <= 40:
        return f"{where}.{key}"
    return f"{where}[{show(key)}]"


def check_arguments(
    schema: Mapping[str, Param],
    params: Mapping[Any, Any],
    where: str,
    target: str,
    complete: bool = False,
) -> dict[str, Any]:
    """The constructor arguments `params` (no `_target_`) of `target`, each checked
    against `schema`; `complete`: every argument of the schema must be present."""
    if not isinstance(params, Mapping):
        raise ModelConfigError(f"{where} = {show(params)}: a mapping of arguments expected")
    kwargs: dict[str, Any] = {}
    for key, value in params.items():
        if isinstance(key, str) and key.startswith("_"):
            raise ModelConfigError(
                f"{_at(where, key)}: special keys are never honoured (configs are not "
                "instantiated); only _target_ and the class's arguments are allowed"
            )
        if key not in schema:
            raise ModelConfigError(
                f"{_at(where, key)}: not an argument of {target}; allowed: {', '.join(schema)}"
            )
        param = schema[key]
        if not param.accepts(value):
            raise ModelConfigError(f"{_at(where, key)} = {show(value)}: must be {param.describe()}")
        kwargs[key] = param.convert(value)
    missing = [k for k in schema if k not in kwargs] if complete else []
    if missing:
        raise ModelConfigError(f"{where}: lacks {', '.join(missing)}")
    return kwargs
