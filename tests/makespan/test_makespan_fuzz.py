"""Fuzzing the calculator through `preempt.cli.main`: random flags, random small files.

Whatever the input, the command either answers (exit 0) with finite numbers only and,
with --json, strict JSON, or refuses (exit 2) with a message; nothing else escapes.
argparse refuses a flag value by `SystemExit(2)`, which is the console script's exit 2.

About half the examples are plausible throughout, so that they get past every check
and exercise the arithmetic and the printing; in the others one value is odd (nan, inf,
1e308, 1e-320, negative, text, a YAML 1.1 trap, a string for a boolean, a misspelt key),
which is what slips through a missing check (`--hypothesis-show-statistics` shows the
split of exit codes).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from preempt.cli import main

FUZZ = settings(
    max_examples=150,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)

#: Numbers at an edge of a range or of the float type, and text that is almost a number.
WILD_CASES = ["0", "-0", "1e-320", "1e-300", "1e-15", "1e-13", "1e308", "1e12", "1.0000001e12",
    "-1000", "nan", "NaN", "inf", "-inf", "Infinity", "1e8", "5e-1", "", " ", "abc", "0x10",
    "1_000", "--json"]  # fmt: skip
WILD = st.one_of(st.sampled_from(WILD_CASES), st.floats().map(repr), st.text(max_size=6))

#: YAML 1.1 traps (1e308, 5e-1, 017, yes, 1:30), quoted strings, odd tokens, as written.
WILD_SCALAR_CASES = ["1e308", "1e-15", "5e-1", "1E3", "1.", ".5", ".inf", "-.inf", ".nan", "017",
    "0o17", "0x1f", "1:30", "1_000", "yes", "no", "true", "false", '"false"', '"0.5"', "~",
    "null", "[]", "{}", "x", "-1", "0", "1e400", "10000000000000000000"]  # fmt: skip
WILD_SCALAR = st.one_of(st.sampled_from(WILD_SCALAR_CASES), st.floats().map(repr))


class Values:
    """Draws the values of one example: plausible ones, except the `odd_at`-th drawn,
    which is odd (-1: none). One odd value among plausible ones is what slips past a
    missing check; several at once would mostly test the first check they meet."""

    def __init__(self, draw: st.DrawFn, odd_at: int) -> None:
        self.draw, self.odd_at, self.drawn = draw, odd_at, 0

    def __call__(
        self, plausible: st.SearchStrategy[Any], odd: st.SearchStrategy[Any] = WILD
    ) -> Any:
        self.drawn += 1
        return self.draw(odd if self.drawn - 1 == self.odd_at else plausible)

    def odd(self) -> bool:
        """Whether to go wrong in a way that is not a value (a misspelt key, a missing count)."""
        return self(st.just(False), st.just(True))


#: Which value of an example is odd: none in about half of the examples (an example
#: draws up to about 25 values).
ODD_AT = st.one_of(st.just(-1), st.integers(0, 25))


def _num(low: float, high: float) -> st.SearchStrategy[str]:
    return st.floats(low, high).map(repr)


PLAUSIBLE_TIME = st.one_of(_num(0.5, 200.0), st.sampled_from(["40", "1e12", "1e-3", "5e-1"]))
PLAUSIBLE_STEP = st.one_of(_num(0.0, 2.0), st.sampled_from(["0", "1", "1e12"]))
PLAUSIBLE_SEED = st.integers(0, 2**63 - 1).map(str)
PLAUSIBLE_EPISODES = st.sampled_from(["0", "2", "300", "1e3"])
ODD_EPISODES = st.sampled_from(["1", "-5", "2000000000", "2e9", "1e400"])
PLAUSIBLE_UNIT = _num(0.01, 0.99)


def _run(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str]:
    capsys.readouterr()
    try:
        rc = main(argv)
    except SystemExit as exc:  # argparse refused a value: exit 2
        rc = exc.code if isinstance(exc.code, int) else 2
    return rc, capsys.readouterr().out


def _reject_constant(name: str) -> float:
    raise AssertionError(f"non-standard JSON constant {name}")


def _check(rc: int, out: str, as_json: bool) -> None:
    event(f"exit {rc}")
    assert rc in (0, 2)
    if rc != 0:
        assert out == ""  # a refusal prints nothing on stdout (the message is logged)
        return
    lowered = out.lower()
    assert "nan" not in lowered and "inf" not in lowered, out  # NaN, Infinity too
    if as_json:
        json.loads(out, parse_constant=_reject_constant)


def probabilities(v: Values) -> list[str]:
    """Six joint probabilities: a distribution (one entry may be odd or nudged off it)."""
    w = v(st.lists(st.floats(0.0, 1.0), min_size=6, max_size=6), st.just([1, 0, 0, 0, 0, 0]))
    total = sum(w)
    p = [repr(x / total) for x in w] if total else ["1", "0", "0", "0", "0", "0"]
    nudged = st.one_of(WILD, st.just(repr(float(p[0]) + 1e-3)), st.just(repr(float(p[0]) * 1e-30)))
    p[0] = v(st.just(p[0]), nudged)
    return v(st.permutations(p), st.just(p))


@FUZZ
@given(data=st.data(), odd_at=ODD_AT, as_json=st.booleans())
def test_reactive_and_preemptive_flags(data, odd_at: int, as_json: bool, capsys) -> None:
    v = Values(data.draw, odd_at)
    argv = ["makespan"]
    if data.draw(st.booleans()):
        p_success = st.one_of(_num(1e-300, 1.0), st.sampled_from(["1", "1e-13"]))
        argv += ["reactive", f"--p-success={v(p_success)}"]
    else:
        names = ["tp", "fn", "tn", "fp", "ncs", "ncf"]
        argv += ["preemptive", f"--mtn={v(PLAUSIBLE_TIME)}"]
        argv += [f"--p-{n}={p}" for n, p in zip(names, probabilities(v), strict=True)]
    argv += [f"--mts={v(PLAUSIBLE_TIME)}", f"--mtf={v(PLAUSIBLE_TIME)}"]
    optional = [
        f"--simulate={v(PLAUSIBLE_EPISODES, ODD_EPISODES)}",
        f"--seed={v(PLAUSIBLE_SEED)}",
        f"--step-s={v(PLAUSIBLE_STEP)}",
    ]
    argv += data.draw(st.lists(st.sampled_from(optional), unique=True, max_size=3))
    argv += ["--json"] if as_json else []
    _check(*_run(argv, capsys), as_json)


def _flow(mapping: dict[str, str]) -> str:
    """A YAML flow mapping with every value written exactly as given."""
    return "{" + ", ".join(f"{k}: {v}" for k, v in mapping.items()) + "}"


def counts_document(v: Values) -> str:
    """A counts/times file in YAML flow style; a count, a mean, n or a key may be odd."""
    count = st.integers(1, 60).map(str)
    counts = {k: v(count, WILD_SCALAR) for k in ("tp", "fn", "tn", "fp", "ncs", "ncf")}
    if v.odd():
        counts.pop(v.draw(st.sampled_from(sorted(counts))))
    mean = st.one_of(_num(1.0, 100.0), st.sampled_from(["1e1", "5e-1"]))
    keys = ["mts_s", "mtf_s", "mtn_s"]
    if v.odd():
        keys[v.draw(st.integers(0, 2))] = v.draw(st.sampled_from(["mts", "mean", "x_s"]))
    times = {}
    for key in keys:
        mean_s = v(mean, WILD_SCALAR)
        with_n = v.draw(st.booleans())
        times[key] = _flow({"mean": mean_s, "n": v(count, WILD_SCALAR)}) if with_n else mean_s
    return f"counts: {_flow(counts)}\ntimes: {_flow(times)}\n"


@FUZZ
@given(data=st.data(), odd_at=ODD_AT, as_json=st.booleans())
def test_observed_and_decide_files(
    data, odd_at: int, as_json: bool, tmp_path: Path, capsys
) -> None:
    v = Values(data.draw, odd_at)
    path = tmp_path / "counts.yaml"
    path.write_text(counts_document(v))
    if data.draw(st.booleans()):
        argv = [
            "makespan",
            "observed",
            str(path),
            f"--simulate={v(PLAUSIBLE_EPISODES, ODD_EPISODES)}",
        ]
    else:
        draws = v(st.sampled_from(["100", "400", "1e3"]), st.sampled_from(["99", "1e8", "1e400"]))
        alpha = st.one_of(_num(1e-3, 50.0), st.sampled_from(["1e6", "1e-300"]))
        argv = ["makespan", "decide", str(path), f"--draws={draws}"]
        argv += [f"--level={v(PLAUSIBLE_UNIT)}", f"--credible-mass={v(PLAUSIBLE_UNIT)}"]
        argv += [f"--prior-alpha={v(alpha)}"]
    argv += [f"--seed={v(PLAUSIBLE_SEED)}", f"--step-s={v(PLAUSIBLE_STEP)}"]
    argv += ["--json"] if as_json else []
    _check(*_run(argv, capsys), as_json)


def graph_document(v: Values) -> str:
    """A small retry graph, Run -> A -> Done | Broken | back to Run, with one thing odd:
    a value, a boolean written as a string, a misspelt key, an unknown state."""
    odd_flag = st.sampled_from(['"true"', "false", '"false"', "yes", "no", "1", "0", "~"])
    dwell = st.one_of(_num(0.0, 50.0), st.sampled_from(["1e1", "0"]))
    p_done = v(st.sampled_from(["0.5", "1e-13", "5e-1", "1"]), WILD_SCALAR)
    p_back = {"0.5": "0.5", "1e-13": "0.9999999999999", "5e-1": "5e-1", "1": "0"}.get(p_done, "1")
    states = [
        {"name": "Run"},
        {"name": "A", "dwell_s": v(dwell, WILD_SCALAR), "absorbing": v(st.just("false"), odd_flag)},
        {"name": "Done", "absorbing": v(st.just("true"), odd_flag)},
        {"name": "Broken", "absorbing": v(st.just("true"), odd_flag)},
    ]
    p_broken = v(st.just("0"), st.sampled_from(["0.1", "1e-15", "-0.1", "1e308", "1e-320"]))
    edges = [
        {"src": "Run", "dst": "A", "prob": "1", "kind": "success"},
        {"src": "A", "dst": "Done", "prob": p_done, "kind": "success"},
        {"src": "A", "dst": "Run", "prob": p_back, "kind": "failure"},
        {"src": "A", "dst": "Broken", "prob": p_broken, "kind": "catastrophic"},
    ]
    if v.odd():
        typo = [{"kind": "purple"}, {"dst": "Nowhere"}, {"p": "1"}, {"dwell": "3"}, {"name": "[]"}]
        v.draw(st.sampled_from(edges + states)).update(v.draw(st.sampled_from(typo)))
    lines = ["name: fuzz", "states:", *(f"  - {_flow(s)}" for s in states)]
    return "\n".join([*lines, "edges:", *(f"  - {_flow(e)}" for e in edges)]) + "\n"


@FUZZ
@given(data=st.data(), odd_at=ODD_AT, as_json=st.booleans())
def test_graph_files(data, odd_at: int, as_json: bool, tmp_path: Path, capsys) -> None:
    v = Values(data.draw, odd_at)
    path = tmp_path / "graph.yaml"
    path.write_text(graph_document(v))
    argv = ["makespan", "graph", str(path), f"--step-s={v(PLAUSIBLE_STEP)}"]
    if data.draw(st.booleans()):
        argv.append(f"--given={v(st.just('Done'), st.sampled_from(['Broken', 'A', 'Nowhere']))}")
    argv += ["--json"] if as_json else []
    _check(*_run(argv, capsys), as_json)


JSON = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats() | st.text(max_size=4),
    lambda inner: (
        st.lists(inner, max_size=3)
        | st.dictionaries(st.sampled_from(["counts", "times", "states", "edges", "tp", "x"]), inner)
    ),
    max_leaves=12,
)


@FUZZ
@given(raw=JSON, sub=st.sampled_from(["observed", "decide", "graph"]))
def test_any_json_document(raw, sub: str, tmp_path: Path, capsys) -> None:
    """Arbitrary JSON (NaN and Infinity too, as Python writes them) in every reader."""
    path = tmp_path / "doc.json"
    path.write_text(json.dumps(raw))
    _check(*_run(["makespan", sub, str(path), "--json"], capsys), True)
