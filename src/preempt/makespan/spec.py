"""A retry graph as data: states, edges with probabilities, mean dwell times, absorbing states.

The paper's chains (Fig. 3A/3B) and any user's own retry loop are instances of
`ChainSpec`. The same object drives the mathematics (`preempt.makespan.solver`) and, later,
the MDP/MJP figures, so pictures and maths cannot drift apart.

The spec in words:

- `states`: every state once, each with a mean dwell time in seconds (`dwell`, 0 for an
  "instantaneous" decision state such as Run) and `absorbing=True` for the end states
  (Done, and Broken for unrecoverable failures). Absorbing states have no outgoing edges.
- `edges`: `Edge(src, dst, prob, kind)`; the probabilities leaving each transient state
  sum to 1. `kind` says which path of the paper's figure an edge belongs to: a success
  path (green, costs MTS), a failure path (red, MTF), a negative classification (orange,
  MTN), or an unrecoverable failure.
- `start`: where an episode begins (Run).

Probabilities and dwell times may be numbers or sympy expressions (symbols such as
`p_TP`, `MTS`); `ChainSpec.subs` turns a symbolic spec into a numeric one. Time is spent in
states, not on edges: an outcome state (TP, FN, ...) holds the attempt for its mean time.
"""

from __future__ import annotations

import enum
import math
from collections import Counter
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from typing import Any

import sympy as sp

from preempt.makespan.params import MAX_TIME_S, MakespanInputError
from preempt.numfmt import sci

#: A probability or a time: a plain number or a sympy expression.
Value = float | sp.Expr

#: Tolerance for "probabilities leaving a state sum to 1".
SUM_TOL = 1e-9
#: The largest retry graph `spec_from_mapping` reads (the sparse solver handles this in
#: seconds; reading the file is what grows).
MAX_STATES = 100_000
MAX_EDGES = 1_000_000
#: The keys of a spec file, of a state and of an edge (others are typos: refused).
SPEC_KEYS = ("name", "description", "start", "states", "edges")
STATE_KEYS = ("name", "dwell_s", "absorbing", "label")
EDGE_KEYS = ("src", "dst", "prob", "kind")


class EdgeKind(enum.StrEnum):
    """Which path of Fig. 3B an edge belongs to (the figure's colour and dash style)."""

    SUCCESS = "success"  # green, long-dashed: costs MTS, ends in Done
    FAILURE = "failure"  # red, short-dashed: costs MTF, back to Run
    NEGATIVE = "negative"  # orange, dot-dash: a negative classification, costs MTN
    CATASTROPHIC = "catastrophic"  # beyond the paper: an unrecoverable failure


@dataclass(frozen=True)
class State:
    """One state: its mean dwell time in seconds (0: passes through at once)."""

    name: str
    dwell: Value = 0.0
    absorbing: bool = False
    label: str = ""


@dataclass(frozen=True)
class Edge:
    """A transition `src -> dst` taken with probability `prob`."""

    src: str
    dst: str
    prob: Value
    kind: EdgeKind


@dataclass(frozen=True)
class ChainSpec:
    """An absorbing retry chain; see the module docstring for the spec in words."""

    name: str
    states: tuple[State, ...]
    edges: tuple[Edge, ...]
    start: str = "Run"
    description: str = ""
    _index: dict[str, int] = field(init=False, repr=False, compare=False, hash=False)
    _out: dict[str, tuple[Edge, ...]] = field(init=False, repr=False, compare=False, hash=False)
    _transient: tuple[State, ...] = field(init=False, repr=False, compare=False, hash=False)

    def __post_init__(self) -> None:
        names = [s.name for s in self.states]
        if len(set(names)) != len(names):
            twice = sorted(n for n, k in Counter(names).items() if k > 1)
            raise MakespanInputError(f"chain {self.name!r}: duplicate state names {twice}")
        index = {n: i for i, n in enumerate(names)}
        object.__setattr__(self, "_index", index)
        out: dict[str, list[Edge]] = {}
        for e in self.edges:
            out.setdefault(e.src, []).append(e)
        object.__setattr__(self, "_out", {k: tuple(v) for k, v in out.items()})
        object.__setattr__(self, "_transient", tuple(s for s in self.states if not s.absorbing))
        if self.start not in index:
            raise MakespanInputError(f"chain {self.name!r}: start state {self.start!r} unknown")
        if self.state(self.start).absorbing:
            raise MakespanInputError(f"chain {self.name!r}: start state must be transient")
        if not any(s.absorbing for s in self.states):
            raise MakespanInputError(f"chain {self.name!r}: needs at least one absorbing state")
        for e in self.edges:
            for end in (e.src, e.dst):
                if end not in index:
                    raise MakespanInputError(
                        f"chain {self.name!r}: edge {e.src}->{e.dst} names unknown state {end!r}"
                    )
            if self.state(e.src).absorbing:
                raise MakespanInputError(
                    f"chain {self.name!r}: absorbing state {e.src!r} has an outgoing edge"
                )
        for s in self.transient:
            if not self.out_edges(s.name):
                raise MakespanInputError(
                    f"chain {self.name!r}: transient state {s.name!r} has no outgoing edge"
                )

    # -- structure -----------------------------------------------------------------------
    def state(self, name: str) -> State:
        return self.states[self._index[name]]

    @property
    def transient(self) -> tuple[State, ...]:
        return self._transient

    @property
    def absorbing(self) -> tuple[State, ...]:
        return tuple(s for s in self.states if s.absorbing)

    def out_edges(self, name: str) -> tuple[Edge, ...]:
        return self._out.get(name, ())

    @property
    def is_numeric(self) -> bool:
        """True when every probability and dwell time is a plain number."""
        values: list[Any] = [e.prob for e in self.edges] + [s.dwell for s in self.states]
        return all(_as_float(v) is not None for v in values)

    @property
    def symbols(self) -> set[sp.Symbol]:
        """The free sympy symbols of the spec (empty for a numeric spec)."""
        out: set[sp.Symbol] = set()
        for v in [e.prob for e in self.edges] + [s.dwell for s in self.states]:
            if isinstance(v, sp.Basic):
                out |= v.free_symbols  # type: ignore[arg-type]
        return out

    # -- substitution and checks ---------------------------------------------------------
    def subs(self, values: Mapping[str, float]) -> ChainSpec:
        """A numeric copy with each symbol replaced by `values[symbol name]`."""
        missing = sorted(s.name for s in self.symbols if s.name not in values)
        if missing:
            raise MakespanInputError(f"chain {self.name!r}: no value given for {missing}")
        try:
            table = {s: float(values[s.name]) for s in self.symbols}
        except (TypeError, ValueError) as err:
            raise MakespanInputError(
                f"chain {self.name!r}: values must be numbers ({err})"
            ) from err

        def num(v: Value) -> float:
            return float(sp.sympify(v).subs(table)) if isinstance(v, sp.Basic) else float(v)

        states = tuple(replace(s, dwell=num(s.dwell)) for s in self.states)
        edges = tuple(replace(e, prob=num(e.prob)) for e in self.edges)
        out = replace(self, states=states, edges=edges)
        out.check_numeric()
        return out

    def check_numeric(self) -> None:
        """Raise `MakespanInputError` unless this is a valid numeric chain."""
        for s in self.states:
            d = _as_float(s.dwell)
            if d is None or not math.isfinite(d) or d < 0 or d > MAX_TIME_S:
                raise MakespanInputError(
                    f"chain {self.name!r}: state {s.name!r} dwell time {s.dwell!r} must be a "
                    f"finite number of seconds in [0, {sci(MAX_TIME_S)}]"
                )
        for s in self.transient:
            probs = [_as_float(e.prob) for e in self.out_edges(s.name)]
            if any(p is None or not math.isfinite(p) or p < 0 or p > 1 for p in probs):
                raise MakespanInputError(
                    f"chain {self.name!r}: edges leaving {s.name!r} have probabilities {probs}; "
                    "each must be a finite number in [0, 1]"
                )
            total = math.fsum(p for p in probs if p is not None)
            if abs(total - 1.0) > SUM_TOL:
                raise MakespanInputError(
                    f"chain {self.name!r}: probabilities leaving {s.name!r} sum to {total!r}, not 1"
                )


def _as_float(v: Any) -> float | None:
    if isinstance(v, bool):
        return None
    if isinstance(v, int | float):
        return float(v)
    if isinstance(v, sp.Basic) and v.is_number:
        return float(v)
    return None


def spec_from_mapping(raw: Any, source: str = "spec") -> ChainSpec:
    """A numeric `ChainSpec` from a parsed YAML/JSON mapping (no code is evaluated).

    ```yaml
    name: my task
    start: Run
    states:
      - {name: Run}                       # dwell_s defaults to 0
      - {name: Try, dwell_s: 12.0}
      - {name: Done, absorbing: true}
    edges:
      - {src: Run, dst: Try, prob: 1.0, kind: success}
      - {src: Try, dst: Done, prob: 0.7, kind: success}
      - {src: Try, dst: Run, prob: 0.3, kind: failure}
    ```

    Every value is checked where it is read, and the error names it (`FILE: edges[2].prob
    = ...`): every edge needs `src`, `dst`, `prob` and `kind` (a missing kind is an
    error, not a silent failure edge), `absorbing` must be a boolean (the string "false"
    is refused, not read as true), numbers must be numbers, and unknown keys are refused
    as the typos they are.
    """
    where = _keys(raw, SPEC_KEYS, source, "the spec")
    states_raw = _items(raw, "states", MAX_STATES, where)
    edges_raw = _items(raw, "edges", MAX_EDGES, where)
    states = tuple(_state(s, f"{where}: states[{i}]") for i, s in enumerate(states_raw))
    edges = tuple(_edge(e, f"{where}: edges[{i}]") for i, e in enumerate(edges_raw))
    name = _name(raw.get("name", source), f"{where}: name")
    start = _name(raw.get("start", "Run"), f"{where}: start")
    try:
        spec = ChainSpec(name, states, edges, start, str(raw.get("description", "")))
        spec.check_numeric()
    except MakespanInputError as err:
        raise MakespanInputError(f"{where}: {err}" if name != where else str(err)) from err
    return spec


def _keys(raw: Any, allowed: tuple[str, ...], where: str, what: str) -> str:
    """`where` if `raw` is a mapping with only `allowed` keys, else a named error."""
    if not isinstance(raw, Mapping):
        raise MakespanInputError(f"{where}: {what} must be a mapping with keys {list(allowed)}")
    unknown = sorted(str(k) for k in raw if k not in allowed)
    if unknown:
        raise MakespanInputError(f"{where}: unknown keys {unknown}; expected {list(allowed)}")
    return where


def _items(raw: Mapping[str, Any], key: str, limit: int, where: str) -> list[Any]:
    value = raw.get(key)
    if not isinstance(value, list):
        raise MakespanInputError(f"{where}: malformed spec: '{key}' missing or not a list")
    if len(value) > limit:
        raise MakespanInputError(f"{where}: {len(value)} {key}; at most {limit} are supported")
    return value


def _state(raw: Any, where: str) -> State:
    _keys(raw, STATE_KEYS, where, "a state")
    if "name" not in raw:
        raise MakespanInputError(f"{where}: 'name' missing")
    return State(
        name=_name(raw["name"], f"{where}.name"),
        dwell=_number(raw.get("dwell_s", 0.0), f"{where}.dwell_s"),
        absorbing=_flag(raw.get("absorbing", False), f"{where}.absorbing"),
        label=str(raw.get("label", "")),
    )


def _edge(raw: Any, where: str) -> Edge:
    _keys(raw, EDGE_KEYS, where, "an edge")
    kinds = [k.value for k in EdgeKind]
    missing = [k for k in EDGE_KEYS if k not in raw]
    if missing:
        hint = f" (kind: one of {sorted(kinds)})" if "kind" in missing else ""
        raise MakespanInputError(f"{where}: {missing} missing{hint}")
    kind = raw["kind"]
    if kind not in kinds:
        raise MakespanInputError(f"{where}.kind = {kind!r}; use one of {sorted(kinds)}")
    return Edge(
        _name(raw["src"], f"{where}.src"),
        _name(raw["dst"], f"{where}.dst"),
        _number(raw["prob"], f"{where}.prob"),
        EdgeKind(kind),
    )


def _name(v: Any, where: str) -> str:
    """A state's name: a string (an integer is read as its digits)."""
    if isinstance(v, bool) or not isinstance(v, str | int):
        raise MakespanInputError(f"{where} = {v!r}: must be a name (a string)")
    return str(v)


def _flag(v: Any, where: str) -> bool:
    """A YAML/JSON boolean only: `bool("false")` is True, so strings are refused."""
    if not isinstance(v, bool):
        raise MakespanInputError(f"{where} = {v!r}: must be true or false (unquoted)")
    return v


def _number(v: Any, where: str) -> float:
    if isinstance(v, bool) or not isinstance(v, int | float):
        raise MakespanInputError(f"{where} = {v!r}: must be a number")
    try:
        return float(v)
    except OverflowError as err:  # an integer beyond the float range
        raise MakespanInputError(f"{where} = {v!r}: must be a finite number") from err
