"""Inputs the calculator used to get wrong with exit 0, and the limits that replaced them.

Each case of issue 12 (points 4, 5 and the graph size of 7) is here as the user typed it:
it is now refused with the flag and its range, or answered with finite numbers, and the
simulations and solvers it needed keep their numbers where they were right.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from preempt.cli import main
from preempt.makespan import decision, simulate, solver
from preempt.makespan.decision import Observations, decide
from preempt.makespan.params import MakespanInputError, PreemptiveParams, ReactiveParams
from preempt.makespan.spec import spec_from_mapping

COUNTS = """counts: {tp: 30, fn: 5, tn: 25, fp: 5, ncs: 15, ncf: 20}
times: {mts_s: 40.0, mtf_s: 60.0, mtn_s: {mean: 36.26, n: 30}}
"""
REACTIVE = ["makespan", "reactive", "--p-success", "0.5", "--mts", "40", "--mtf", "60"]
POINT = PreemptiveParams(0.3, 0.05, 0.25, 0.05, 0.15, 0.2, 41.0, 58.0, 36.26)


@pytest.fixture
def counts_file(tmp_path: Path) -> Path:
    path = tmp_path / "counts.yaml"
    path.write_text(COUNTS)
    return path


def _exit(argv: list[str]) -> int:
    try:
        return main(argv)
    except SystemExit as exc:  # argparse refuses a flag value
        return int(exc.code)


@pytest.mark.parametrize(
    ("argv", "flag", "allowed"),
    [
        (["decide", "{counts}", "--step-s", "-1000"], "--step-s", "[0, 1e12]"),
        (["decide", "{counts}", "--step-s", "nan", "--json"], "--step-s", "[0, 1e12]"),
        (["decide", "{counts}", "--prior-alpha", "inf"], "--prior-alpha", "(0, 1e6]"),
        (["decide", "{counts}", "--draws", "1e8"], "--draws", "[100, 1e7]"),
        (["decide", "{counts}", "--level", "1"], "--level", "(0, 1)"),
        (["reactive", "--p-success", "0.5", "--mts", "1e308", "--mtf", "60"], "--mts", "(0, 1e12]"),
        ([*REACTIVE[1:], "--simulate", "2000000000"], "--simulate", "[2, 1e8]"),
        ([*REACTIVE[1:], "--simulate", "1", "--json"], "--simulate", "or 0"),
        ([*REACTIVE[1:], "--seed", "-1"], "--seed", "[0, 9223372036854775807]"),
        (["graph", "{counts}", "--step-s", "inf"], "--step-s", "[0, 1e12]"),
        (["observed", "{counts}", "--step-s", "1e13"], "--step-s", "[0, 1e12]"),
    ],
)  # fmt: skip
def test_flags_out_of_range_are_refused_with_the_range(
    argv: list[str], flag: str, allowed: str, counts_file: Path, capsys
) -> None:
    argv = ["makespan", *(str(counts_file) if a == "{counts}" else a for a in argv)]
    assert _exit(argv) == 2
    out, err = capsys.readouterr()
    assert out == ""
    message = err.strip().splitlines()[-1]  # one line after the usage
    assert flag in message and allowed in message and "Traceback" not in err


def test_integer_flags_accept_exponent_notation(capsys) -> None:
    assert main([*REACTIVE, "--simulate", "1e3", "--json"]) == 0
    assert "monte_carlo_s" in json.loads(capsys.readouterr().out)


@pytest.mark.parametrize("p_success", ["1e-320", "1e-310"])
def test_overflowing_result_is_refused_in_words(p_success: str, capsys, caplog) -> None:
    argv = ["makespan", "reactive", "--p-success", p_success, "--mts", "1", "--mtf", "1"]
    assert main([*argv, "--json"]) == 2
    assert capsys.readouterr().out == ""
    assert "not a finite number" in caplog.text and "success probability" in caplog.text


def test_tiny_but_representable_success_is_answered(capsys) -> None:
    argv = ["makespan", "reactive", "--p-success", "1e-13", "--mts", "10", "--mtf", "10"]
    assert main([*argv, "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["continuous_s"] == pytest.approx(1e14)
    assert out["expected_attempts"] == pytest.approx(1e13)


def test_json_output_is_strict(counts_file: Path, capsys) -> None:
    strict = {"parse_constant": lambda name: pytest.fail(f"JSON constant {name}")}
    for argv in (
        [*REACTIVE, "--simulate", "500"],
        ["makespan", "observed", str(counts_file), "--step-s", "0"],
        ["makespan", "decide", str(counts_file), "--draws", "500"],
    ):
        assert main([*argv, "--json"]) == 0
        json.loads(capsys.readouterr().out, **strict)


# -- YAML and JSON files ---------------------------------------------------------------
GRAPH = """name: rare success
states:
  - {name: Run}
  - {name: T, dwell_s: DWELL}
  - {name: Done, absorbing: true}
edges:
  - {src: Run, dst: T, prob: 1, kind: success}
  - {src: T, dst: Done, prob: P_DONE, kind: success}
  - {src: T, dst: Run, prob: P_BACK, kind: failure}
"""


def _graph(tmp_path: Path, dwell: str = "10", p_done: str = "0.5", p_back: str = "0.5") -> Path:
    path = tmp_path / "graph.yaml"
    path.write_text(
        GRAPH.replace("DWELL", dwell).replace("P_DONE", p_done).replace("P_BACK", p_back)
    )
    return path


@pytest.mark.parametrize(
    ("dwell", "p_done", "p_back", "continuous_s"),
    [
        ("1e1", "5e-1", "5e-1", 20.0),  # YAML 1.1 read these three as strings
        ("10", "1e-15", "0.999999999999999", 1e16),
        ("10", "1e-13", "0.9999999999999", 1e14),  # was "I - Q is singular"
    ],
)
def test_graph_numbers_read_as_meant(
    dwell: str, p_done: str, p_back: str, continuous_s: float, tmp_path: Path, capsys
) -> None:
    assert main(["makespan", "graph", str(_graph(tmp_path, dwell, p_done, p_back)), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["time_to_absorption_continuous_s"] == pytest.approx(continuous_s, rel=1e-12)
    assert out["absorption"] == {"Done": 1.0}


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ('{name: T, dwell_s: 10, absorbing: "false"}', "states[1].absorbing = 'false'"),
        ("{name: T, dwell_s: 10, absorbing: yes}", "states[1].absorbing = 'yes'"),
        ("{name: T, dwell: 10}", "unknown keys ['dwell']"),
        ("{name: T, dwell_s: 1e308}", "dwell time 1e+308"),
        ("T", "states[1]: a state must be a mapping"),
    ],
)
def test_graph_values_checked_where_read(text: str, message: str, tmp_path: Path, caplog) -> None:
    path = _graph(tmp_path)
    path.write_text(path.read_text().replace("{name: T, dwell_s: 10}", text))
    assert main(["makespan", "graph", str(path)]) == 2
    assert message in caplog.text and str(path) in caplog.text


def test_json_files_are_json(tmp_path: Path, capsys) -> None:
    """Tabs, 5e-1, 1E1: valid JSON that PyYAML's YAML 1.1 rules refused or misread."""
    graph = tmp_path / "g.json"
    graph.write_text(
        '{\n\t"states": [{"name": "Run"}, {"name": "T", "dwell_s": 1E1},\n'
        '\t\t{"name": "Done", "absorbing": true}],\n\t"edges": [\n'
        '\t\t{"src": "Run", "dst": "T", "prob": 1, "kind": "success"},\n'
        '\t\t{"src": "T", "dst": "Done", "prob": 5e-1, "kind": "success"},\n'
        '\t\t{"src": "T", "dst": "Run", "prob": 5e-1, "kind": "failure"}]\n}\n'
    )
    assert main(["makespan", "graph", str(graph), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["time_to_absorption_continuous_s"] == 20.0
    counts = tmp_path / "c.json"
    raw = {
        "counts": {"tp": 30, "fn": 5, "tn": 25, "fp": 5, "ncs": 15, "ncf": 20},
        "times": {"mts_s": 4e1, "mtf_s": 6e1, "mtn_s": {"mean": 3.626e1, "n": 30}},
    }
    counts.write_text(json.dumps(raw))
    assert main(["makespan", "observed", str(counts), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["inputs"]["mtn_s"] == 36.26
    counts.write_text('{"counts": {"tp": 1,}}')
    assert main(["makespan", "observed", str(counts)]) == 2


def test_counts_file_checks(tmp_path: Path, caplog) -> None:
    path = tmp_path / "c.yaml"
    for text, message in (
        (COUNTS.replace("tp: 30", "tp: 30.0"), "counts.tp = 30.0"),
        (COUNTS.replace("tp: 30", "tp: 10000000000000000"), "counts.tp = 10000000000000000"),
        (COUNTS.replace("mts_s", "mts"), "unknown keys ['mts']"),
        (COUNTS.replace("n: 30", "count: 30"), "expected a mean or {mean, n}"),
        (COUNTS.replace("40.0", ".nan"), "mts_s"),
    ):
        path.write_text(text)
        caplog.clear()
        assert main(["makespan", "observed", str(path)]) == 2
        assert message in caplog.text and str(path) in caplog.text


# -- solver ------------------------------------------------------------------------------
def ladder(stages: int, p: float, dwell: float = 2.0) -> dict:
    """Run -> S0 -> S1 -> ... -> Done; each stage succeeds with p, else back to Run.

    Closed form (N successes in a row): E[stage visits] = (1 - p^N) / ((1 - p) p^N), and
    Run is visited 1 / p^N times.
    """
    states = [{"name": "Run"}] + [{"name": f"S{i}", "dwell_s": dwell} for i in range(stages)]
    edges = [{"src": "Run", "dst": "S0", "prob": 1.0, "kind": "success"}]
    for i in range(stages):
        nxt = f"S{i + 1}" if i < stages - 1 else "Done"
        edges += [
            {"src": f"S{i}", "dst": nxt, "prob": p, "kind": "success"},
            {"src": f"S{i}", "dst": "Run", "prob": 1.0 - p, "kind": "failure"},
        ]
    return {"states": [*states, {"name": "Done", "absorbing": True}], "edges": edges}


def _ladder_times(stages: int, p: float, dwell: float = 2.0) -> tuple[float, float]:
    reach = p**stages
    continuous = dwell * (1.0 - reach) / ((1.0 - p) * reach)
    return continuous, continuous + 1.0 / reach


@pytest.mark.parametrize("exact_max", [solver.EXACT_MAX_STATES, 0])  # exact, then sparse
def test_solvers_match_closed_form(exact_max: int, monkeypatch) -> None:
    monkeypatch.setattr(solver, "EXACT_MAX_STATES", exact_max)
    spec = spec_from_mapping(ladder(60, 0.97))
    sol = solver.solve(spec, 1.0)
    continuous, discrete = _ladder_times(60, 0.97)
    assert sol.continuous_s == pytest.approx(continuous, rel=1e-10)
    assert sol.discrete_s == pytest.approx(discrete, rel=1e-10)
    assert solver.solve_discrete_by_steps(spec, 1.0) == pytest.approx(discrete, rel=1e-10)
    assert solver.conditional_solution(spec, "Done", 1.0).discrete_s == pytest.approx(discrete)


def test_large_graph_is_solved_sparse() -> None:
    """5,000 states (the dense inverse took 81 s and 0.9 GB for 4,000)."""
    spec = spec_from_mapping(ladder(5000, 0.9995))
    assert len(spec.transient) > solver.EXACT_MAX_STATES
    continuous, discrete = _ladder_times(5000, 0.9995)
    sol = solver.solve(spec, 1.0)
    assert sol.continuous_s == pytest.approx(continuous, rel=1e-8)
    assert sol.discrete_s == pytest.approx(discrete, rel=1e-8)


def test_rare_absorption_exact_small_refused_large(monkeypatch) -> None:
    raw = ladder(1, 1e-13, dwell=10.0)
    sol = solver.solve(spec_from_mapping(raw), 0.0)
    assert sol.continuous_s == pytest.approx(1e14, rel=1e-12)
    monkeypatch.setattr(solver, "EXACT_MAX_STATES", 0)
    with pytest.raises(MakespanInputError, match="ill-conditioned") as err:
        solver.solve(spec_from_mapping(raw), 0.0)
    assert "singular" not in str(err.value)


def test_unreachable_loop_is_ignored_and_reachable_one_named() -> None:
    raw = ladder(2, 0.5)
    raw["states"].append({"name": "Island", "dwell_s": 1.0})
    raw["edges"].append({"src": "Island", "dst": "Island", "prob": 1.0, "kind": "failure"})
    assert solver.solve(spec_from_mapping(raw)).visits_of("Island") == 0.0
    raw["edges"][0] = {"src": "Run", "dst": "Island", "prob": 1.0, "kind": "failure"}
    with pytest.raises(MakespanInputError, match="'Island' can be reached"):
        solver.solve(spec_from_mapping(raw))


# -- simulation and decision: bounded memory, same numbers -------------------------------
def test_simulation_numbers_unchanged_below_one_batch() -> None:
    """Pinned from the unbatched implementation (same seed, same stream)."""
    a = simulate.simulate_preemptive(POINT, 50_000, seed=11)
    assert (a.mean_s, a.se_s, a.mean_attempts) == (97.77307259752628, 0.4580313436171651, 2.22146)
    b = simulate.simulate_reactive(ReactiveParams(0.498, 41.0, 58.0), 20_001, seed=3, step_s=1.0)
    assert (b.mean_s, b.se_s) == (100.40194776269098, 0.7665905090572216)


def test_batches_pool_exactly(monkeypatch) -> None:
    monkeypatch.setattr(simulate, "EPISODE_CHUNK", 1000)
    mc = simulate.simulate_outcomes(
        simulate.preemptive_types(POINT), 10_501, seed=4, keep_makespans=True
    )
    x = mc.makespans_s
    assert x is not None and x.size == 10_501
    assert mc.mean_s == pytest.approx(x.mean(), rel=1e-12)
    assert mc.se_s == pytest.approx(x.std(ddof=1) / math.sqrt(x.size), rel=1e-9)
    assert sorted(set(simulate._batch_sizes(10_501))) == [954, 955]


def test_simulation_refuses_episodes_it_cannot_draw() -> None:
    with pytest.raises(MakespanInputError, match="cannot be simulated"):
        simulate.simulate_reactive(ReactiveParams(1e-17, 1.0, 1.0), 100)


def _observations() -> Observations:
    import yaml

    return Observations.from_mapping(yaml.safe_load(COUNTS))


def test_decision_numbers_unchanged_below_one_batch() -> None:
    """Pinned from the unbatched implementation."""
    d = decide(_observations(), draws=5000, seed=2)
    assert d.p_preemption_faster == 0.744
    assert d.expected_saving_s == 4.699797953643091
    assert d.saving_interval_s == (-10.510699066949181, 19.73720481588104)
    assert (d.reactive_mean_s, d.preemptive_mean_s) == (105.45261226216252, 100.75281430851943)


def test_decision_batches_agree(monkeypatch) -> None:
    one = decide(_observations(), draws=4000, seed=5)
    monkeypatch.setattr(decision, "DRAW_CHUNK", 700)
    many = decide(_observations(), draws=4000, seed=5)
    assert many.draws == 4000 and many != one  # another stream, the same posterior
    assert many.expected_saving_s == pytest.approx(one.expected_saving_s, abs=1.0)
    assert many.p_preemption_faster == pytest.approx(one.p_preemption_faster, abs=0.05)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"prior_alpha": math.inf}, "prior_alpha"),
        ({"prior_alpha": 1e7}, "prior_alpha"),
        ({"step_s": -1000.0}, "step_s"),
        ({"step_s": math.nan}, "step_s"),
        ({"draws": 10**8}, "draws"),
        ({"time_prior_rate_s": -1.0}, "time_prior_rate_s"),
    ],
)
def test_decision_arguments_checked(kwargs: dict, message: str) -> None:
    with pytest.raises(MakespanInputError, match=message):
        decide(_observations(), **kwargs)


def test_decision_with_no_chance_of_success_is_refused() -> None:
    obs = Observations.from_mapping(
        {"counts": {"tn": 5, "fp": 3}, "times": {"mts_s": {"mean": 1.0, "n": 1}, "mtf_s": 2.0,
                                                 "mtn_s": 1.0}}
    )  # fmt: skip
    with pytest.raises(MakespanInputError, match="no chance of success"):
        decide(obs, prior_alpha=1e-300, draws=200)
    assert np.isfinite(decide(obs, draws=200).expected_saving_s)
