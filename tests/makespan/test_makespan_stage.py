"""The stage: metrics, sweep table, and the rows and section built from them; the sweep."""

from __future__ import annotations

import copy
import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from preempt.config import load_params
from preempt.makespan import formulas
from preempt.makespan.params import MakespanInputError, PredictorRates, ReactiveParams
from preempt.makespan.sweep import SWEEP_PARAMETERS, OperatingPoint, break_even, sweep
from preempt.paths import PROJECT_ROOT
from preempt.report.makespan import fragment
from preempt.report.rows import Fragment
from preempt.schema import ConfigError, validate
from preempt.stages.makespan import run_stage

PARAMS = load_params(PROJECT_ROOT / "params.yaml")
#: the sweep's range of times, as conf/makespan/paper.yaml sets it
TIME_FACTOR = PARAMS["makespan"]["sweep"]["time_factor"]


@pytest.fixture
def cfg() -> dict:
    cfg = dict(PARAMS["makespan"])
    cfg["simulate_episodes"] = 20_000
    cfg["sweep"] = {**cfg["sweep"], "points": 11}
    return cfg


def _run(tmp_path: Path, stats_file: Path, cfg: dict, op: Path | None = None) -> dict:
    return run_stage(stats_file, cfg, tmp_path / "m.json", tmp_path / "sweep.csv", op)


def _fragment(tmp_path: Path) -> Fragment:
    """The report's rows and section from the metrics the stage wrote."""
    return fragment({"makespan": json.loads((tmp_path / "m.json").read_text())}, PARAMS)


def test_stage_outputs(tmp_path: Path, stats_file: Path, cfg: dict) -> None:
    numbers = _run(tmp_path, stats_file, cfg)
    frag = _fragment(tmp_path)
    rows = {r.id: r for r in frag.rows}
    assert set(rows) == {"eq9_reactive_predicted_s", "eq9_error_pct", "eq1_printed_vs_derived"}
    r = ReactiveParams(0.498, 41.0, 58.0)
    derived = formulas.reactive_makespan(r, 1.0)
    assert rows["eq9_reactive_predicted_s"].reproduced == pytest.approx(derived)
    assert rows["eq9_error_pct"].reproduced == pytest.approx(100 * (derived - 101.6) / 101.6)
    assert rows["eq1_printed_vs_derived"].reproduced < 0  # printed omits P_NCF: too small
    assert "placeholder" in rows["eq1_printed_vs_derived"].note.lower()
    assert "P_NCF" in frag.sections[0].markdown
    metrics = json.loads((tmp_path / "m.json").read_text())
    assert metrics["operating_point"]["predictor_is_placeholder"] is True
    assert metrics["derived_forms"]["Eq. 1 (preemptive)"]["agrees_with_printed"] is False
    # the difference the section shows is in the metrics (the report computes nothing)
    assert metrics["derived_forms"]["Eq. 9 (reactive)"]["printed_minus_derived"] == "0"
    eq1_gap = metrics["derived_forms"]["Eq. 1 (preemptive)"]["printed_minus_derived"]
    assert eq1_gap.startswith("-p_NCF*")
    assert f"printed - derived = {eq1_gap}" in frag.sections[0].markdown
    mc = numbers["reactive"]
    assert abs(mc["monte_carlo_s"] - mc["continuous_s"]) < 4.5 * mc["monte_carlo_se_s"]
    table = pd.read_csv(tmp_path / "sweep.csv")
    assert set(table["parameter"]) == set(SWEEP_PARAMETERS)
    assert table.groupby("parameter")["is_experimental"].sum().eq(1).all()


def test_operating_point_json_replaces_placeholder(
    tmp_path: Path, stats_file: Path, cfg: dict
) -> None:
    op = tmp_path / "op.json"
    op.write_text(json.dumps({
        "mtn_s": 20.0, "pos_given_success": 0.7, "neg_given_success": 0.0,
        "neg_given_failure": 0.6, "pos_given_failure": 0.1,
    }))  # fmt: skip
    numbers = _run(tmp_path, stats_file, cfg, op)
    assert numbers["operating_point"]["predictor_is_placeholder"] is False
    assert numbers["operating_point"]["mtn_s"] == 20.0
    rows = {r.id: r for r in _fragment(tmp_path).rows}
    assert "placeholder" not in rows["eq1_printed_vs_derived"].note.lower()


def test_bad_stats_file_named(tmp_path: Path, cfg: dict) -> None:
    bad = tmp_path / "stats.json"
    bad.write_text('{\n  "reactive": \n')
    with pytest.raises(MakespanInputError, match=r"stats.json: line \d"):
        _run(tmp_path, bad, cfg)
    bad.write_text(json.dumps({"reactive": {"p_success": 0.5}}))
    with pytest.raises(MakespanInputError, match="missing key"):
        _run(tmp_path, bad, cfg)


def test_sweep_regions() -> None:
    op = OperatingPoint(0.5, 40.0, 60.0, 20.0, PredictorRates(0.6, 0.1, 0.6, 0.1))
    table = sweep(op, points=21, time_factor=TIME_FACTOR)
    p_fail = table[table["parameter"] == "p_fail"].sort_values("value")
    # Preemption helps when failures are common; with no failures it can only cost (FN).
    assert not p_fail.iloc[0]["preemption_helps"] and p_fail.iloc[-1]["preemption_helps"]
    mtn = table[table["parameter"] == "mtn_s"]
    assert (mtn.loc[mtn["value"] >= 60.0, "regime"] != "valid").all()
    fn = table[table["parameter"] == "neg_given_success"].sort_values("value")
    assert fn["saved_s"].is_monotonic_decreasing
    exp = table[table["is_experimental"]]
    assert exp["saved_s"].nunique() == 1  # the same point, whichever parameter is swept


def test_sweep_rates_move_against_a_rate_of_other_cost() -> None:
    op = OperatingPoint(0.5, 40.0, 60.0, 20.0, PredictorRates(0.6, 0.1, 0.6, 0.1))
    table = sweep(op, points=21, time_factor=TIME_FACTOR)
    tp = table[table["parameter"] == "pos_given_success"].sort_values("value")
    # TP against FN, NCS held (TP against NCS would be flat: both cost MTS and end)
    assert np.allclose(tp["p_ncs"], 0.5 * 0.3) and tp["value"].max() == pytest.approx(0.7)
    assert np.allclose(tp["p_tp"] + tp["p_fn"], 0.5 * 0.7)
    assert tp["preemptive_s"].is_monotonic_decreasing and tp["preemptive_s"].nunique() > 10
    fp = table[table["parameter"] == "pos_given_failure"].sort_values("value")
    # FP against TN, NCF held: an FP is a failure left to run (FP against NCF: flat)
    assert np.allclose(fp["p_ncf"], 0.5 * 0.3) and fp["value"].max() == pytest.approx(0.7)
    assert fp["preemptive_s"].is_monotonic_increasing and fp["preemptive_s"].nunique() > 10
    fn = table[table["parameter"] == "neg_given_success"]
    assert np.allclose(fn["p_tp"], 0.5 * 0.6)  # FN against NCS, TP held


def test_sweep_skips_points_where_no_episode_ends() -> None:
    # A detector that never says Pos: P(Neg | success) = 1 aborts every success (infinite).
    op = OperatingPoint(0.5, 40.0, 60.0, 20.0, PredictorRates(0.0, 0.0, 0.1, 0.0))
    fn = sweep(op, points=11, time_factor=TIME_FACTOR)
    fn = fn[fn["parameter"] == "neg_given_success"]
    assert fn["value"].max() < 1.0 and len(fn) == 10
    assert np.isfinite(fn["preemptive_s"]).all()


def test_stage_names_a_failed_validity_condition(tmp_path: Path, cfg: dict) -> None:
    # The real experiment has MTS (about 31.7 s) below the printed MTN = 36.26 s.
    stats = {
        "reactive": {"p_success": 0.498, "mts_s": 31.7, "mtf_s": 69.3, "makespan_mean_s": 101.6},
        "preemptive": {"makespan_mean_s": 83.4},
    }
    path = tmp_path / "stats.json"
    path.write_text(json.dumps(stats))
    numbers = _run(tmp_path, path, cfg)
    assert numbers["preemptive"]["regime"] == "mtn_ge_mts"
    assert numbers["preemptive"]["derived_s"] < numbers["preemptive"]["eq1_chain_s"]
    section_md = _fragment(tmp_path).sections[0].markdown
    assert "validity condition fails" in section_md and "MTN (36.26 s) ≥ MTS" in section_md


def test_break_even_is_where_saving_vanishes() -> None:
    op = OperatingPoint(0.5, 40.0, 60.0, 20.0, PredictorRates(0.6, 0.1, 0.6, 0.1))
    table = sweep(op, parameters=("p_fail",), points=201, time_factor=TIME_FACTOR)
    roots = break_even(table)["p_fail"]
    assert len(roots) == 1
    # Check against the closed form: the saving at the root is ~0.
    at = op.with_value("p_fail", roots[0])
    saved = formulas.reactive_makespan(at.reactive()) - formulas.preemptive_makespan(
        at.preemptive()
    )
    assert abs(saved) < 0.05


def test_apply_validity_off_uses_eq1_chain(tmp_path: Path, cfg: dict) -> None:
    stats = {
        "reactive": {"p_success": 0.498, "mts_s": 31.7, "mtf_s": 69.3, "makespan_mean_s": 101.6},
        "preemptive": {"makespan_mean_s": 83.4},
    }
    path = tmp_path / "stats.json"
    path.write_text(json.dumps(stats))
    numbers = _run(tmp_path, path, {**cfg, "apply_validity": False})
    pre = numbers["preemptive"]
    assert pre["derived_s"] == pytest.approx(pre["eq1_chain_s"])
    assert abs(pre["monte_carlo_s"] - pre["continuous_s"]) < 4.5 * pre["monte_carlo_se_s"]
    table = pd.read_csv(tmp_path / "sweep.csv")
    assert (table["regime"] == "eq1_chain").all()


def test_a_detector_that_never_says_neg_has_no_mtn_and_needs_none(
    tmp_path: Path, stats_file: Path, cfg: dict
) -> None:
    never_neg = {
        "mtn_s": None,
        "pos_given_success": 0.9,
        "neg_given_success": 0.0,
        "neg_given_failure": 0.0,
        "pos_given_failure": 0.4,
    }
    op = tmp_path / "op.json"
    op.write_text(json.dumps(never_neg))
    numbers = _run(tmp_path, stats_file, cfg, op)
    point = numbers["operating_point"]
    assert point["mtn_assumed"] is True
    assert point["mtn_s"] == cfg["predictor_placeholder"]["mtn_s"]
    # Eq. 1 does not depend on the stand-in: another MTN gives the same makespan
    op.write_text(json.dumps({**never_neg, "mtn_s": 5.0}))
    other = _run(tmp_path, stats_file, cfg, op)
    assert other["operating_point"]["mtn_assumed"] is False
    assert other["preemptive"]["eq1_chain_s"] == pytest.approx(numbers["preemptive"]["eq1_chain_s"])
    op.write_text(json.dumps({**never_neg, "neg_given_failure": 0.2}))
    with pytest.raises(MakespanInputError, match="mtn_s is null although"):
        _run(tmp_path, stats_file, cfg, op)


@pytest.mark.parametrize("parameters", [[], ["p_fail", "mtx_s"]])
def test_sweep_parameters_must_be_known(
    tmp_path: Path, stats_file: Path, cfg: dict, parameters: list[str]
) -> None:
    cfg["sweep"] = {**cfg["sweep"], "parameters": parameters}
    with pytest.raises(MakespanInputError, match=r"sweep\.parameters = .*name one or more"):
        _run(tmp_path, stats_file, cfg)


@pytest.mark.parametrize(
    ("path", "key"),
    [
        (("simulate_episodes",), "makespan.simulate_episodes"),
        (("sweep", "points"), "makespan.sweep.points"),
        (("predictor_placeholder", "mtn_s"), "makespan.predictor_placeholder.mtn_s"),
    ],
)
def test_params_makespan_keys_are_required(path: tuple[str, ...], key: str) -> None:
    """The stage reads params['makespan'][...] without defaults: the schema has every key."""
    params = copy.deepcopy(PARAMS)
    node = params["makespan"]
    for part in path[:-1]:
        node = node[part]
    del node[path[-1]]
    with pytest.raises(ConfigError, match=f"missing key {key}"):
        validate(params, "params.yaml")
