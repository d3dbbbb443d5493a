"""The own-task story end to end from the command line only, and its parts' contracts.

rates -> makespan -> break-even -> threshold from a synthetic scores file -> the decision,
every step through `preempt.cli.main` with --json, each answer checked against the one
before it; then the rates conversion, the break-even roots and the scores reader.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from own_task_data import scores_csv, scores_table

from preempt.analysis.select import grid_makespan
from preempt.analysis.threshold import (
    DEFAULT_THRESHOLDS,
    ScoresError,
    choose_rule,
    read_scores,
    traces_from_table,
)
from preempt.cli import main
from preempt.makespan.breakeven import AXES, TaskPoint, axis_break_even, saving_grid
from preempt.makespan.params import MakespanInputError
from preempt.makespan.rates import UserRates
from preempt.paths import PROJECT_ROOT

TASK = ["--mts", "20", "--mtf", "45", "--mtn", "8"]
RATES = ["--p-success", "0.6", "--catch-rate", "0.85", "--false-abort-rate", "0.10"]


def _json(argv: list[str], capsys) -> dict:
    assert main([*argv, "--json"]) == 0, argv
    return json.loads(capsys.readouterr().out)


def test_own_task_end_to_end(tmp_path: Path, capsys) -> None:
    # 1. the makespan with the hoped-for classifier, in rates; the answer to use is named
    pre = _json(["makespan", "preemptive", *RATES, "--undecided-rate", "0.05", *TASK], capsys)
    assert pre["derived_s"] == pytest.approx(17.7 / 0.54)
    assert pre["reactive_baseline"]["derived_s"] == pytest.approx(31 / 0.6)
    assert "derived" in pre["use"]["derived_s"] and "same attempts" in pre["use"]["continuous_s"]
    # 2. break-even along each axis: at each root the saving is 0, and the point pays
    plot = tmp_path / "be.png"
    be = _json(["makespan", "breakeven", *RATES, "--undecided-rate", "0.05", *TASK,
                "--plot", str(plot)], capsys)  # fmt: skip
    assert plot.stat().st_size > 10_000
    assert be["saving_now_s"] == pytest.approx(pre["saved_s"])
    catch = be["axes"]["catch_rate"]
    (root,) = catch["break_even"]
    assert catch["pays_on"] == [[pytest.approx(root), pytest.approx(0.95)]]
    step = ["--catch-rate", f"{root:.10f}"]
    at_root = _json(["makespan", "preemptive", *RATES[:2], *step, *RATES[4:],
                     "--undecided-rate", "0.05", *TASK], capsys)  # fmt: skip
    assert at_root["saved_s"] == pytest.approx(0.0, abs=1e-6)
    # 3. the rule for a classifier we have, from a synthetic scores file
    scores = tmp_path / "scores.csv"
    scores.write_text(scores_csv(80, seed=3))
    counts = tmp_path / "counts.yaml"
    rule = _json(["threshold", str(scores), "--counts", str(counts), "--seed", "1"], capsys)
    assert 0.5 <= rule["rule"]["threshold"] <= 0.999
    lo, hi = rule["predicted_interval_s"]
    assert lo <= rule["predicted_makespan_s"] <= hi < rule["reactive_s"]
    # 4. the decision from the rule's out-of-fold counts: the same makespan, and switch
    observed = _json(["makespan", "observed", str(counts), "--step-s", "1"], capsys)
    assert observed["derived_s"] == pytest.approx(rule["predicted_makespan_s"], rel=1e-9)
    decision = _json(["makespan", "decide", str(counts)], capsys)
    assert decision["recommend_preemption"] is True
    assert decision["p_preemption_faster"] > 0.95


def test_rates_are_the_joint_probabilities() -> None:
    p = UserRates(0.6, 0.85, 0.10, 0.05, 0.02).joint(20, 45, 8)
    assert (p.p_tp, p.p_fn, p.p_ncs) == pytest.approx((0.6 * 0.85, 0.06, 0.03))
    assert (p.p_tn, p.p_fp, p.p_ncf) == pytest.approx((0.34, 0.4 * 0.13, 0.008))


@pytest.mark.parametrize(
    ("rates", "named"),
    [
        ((0.6, 1.2, 0.1), "catch_rate"),
        ((0.0, 0.5, 0.1), "p_success"),
        ((0.6, 0.9, 0.1, 0.0, 0.2), "catch_rate + undecided_failure_rate"),
        ((0.6, 0.5, float("nan")), "false_abort_rate"),
    ],
)
def test_bad_rates_are_named(rates: tuple, named: str) -> None:
    with pytest.raises(MakespanInputError, match=named.replace("+", r"\+")):
        UserRates(*rates)


def test_break_even_roots_are_zeros_of_the_saving() -> None:
    point = TaskPoint(UserRates.symmetric(0.6, 0.85, 0.10, 0.05), 20, 45, 8)
    for axis in ("catch_rate", "false_abort_rate", "p_success"):
        result = axis_break_even(point, axis)
        assert result.break_even, axis
        for root in result.break_even:
            assert saving_grid(**point.arrays(axis, root)) == pytest.approx(0.0, abs=1e-8)
    # a classifier that catches nothing and aborts successes never pays
    bad = TaskPoint(UserRates.symmetric(0.6, 0.0, 0.3, 0.0), 20, 45, 8)
    never = axis_break_even(bad, "false_abort_rate")
    assert never.pays_on == [] and never.verdict().startswith("never pays")
    assert never.saving_now_s < 0


def _check_undecided_axis(point: TaskPoint, result: dict) -> None:
    """The undecided axis passes through the point, keeps its shares' ratio, stays feasible."""
    r = point.rates
    assert result["value"] == pytest.approx(
        r.p_success * r.undecided_success_rate + (1 - r.p_success) * r.undecided_failure_rate
    )
    at_point = point.arrays("undecided_rate", result["value"])
    assert at_point["undecided_success"] == pytest.approx(r.undecided_success_rate)
    assert at_point["undecided_failure"] == pytest.approx(r.undecided_failure_rate)
    assert "p_S u_S + p_F u_F" in result["meaning"]
    low, high = result["range"]
    assert low == 0.0 and result["value"] <= high
    values = np.linspace(low, high, 101)
    kw = point.arrays("undecided_rate", values)
    np.testing.assert_allclose(
        kw["undecided_success"] * r.undecided_failure_rate,
        kw["undecided_failure"] * r.undecided_success_rate,
    )
    slack_s = 1 - r.false_abort_rate - kw["undecided_success"]
    slack_f = 1 - r.catch_rate - kw["undecided_failure"]
    assert min(slack_s.min(), slack_f.min()) == pytest.approx(0.0, abs=1e-12)  # ends at a limit
    assert (slack_s >= -1e-12).all() and (slack_f >= -1e-12).all()
    # an undecided attempt runs to its end like a positive one: the saving is flat here
    saved = saving_grid(**kw)
    assert saved == pytest.approx(np.full_like(values, result["saving_now_s"]))


def test_break_even_at_the_committed_operating_point(capsys) -> None:
    stats = json.loads((PROJECT_ROOT / "metrics/experiment_stats.json").read_text())["reactive"]
    op = json.loads((PROJECT_ROOT / "metrics/detect_operating_point.json").read_text())
    rates = UserRates(
        stats["p_success"],
        catch_rate=op["neg_given_failure"],
        false_abort_rate=op["neg_given_success"],
        undecided_success_rate=1 - op["neg_given_success"] - op["pos_given_success"],
        undecided_failure_rate=1 - op["neg_given_failure"] - op["pos_given_failure"],
    )
    assert rates.undecided_success_rate > 5 * rates.undecided_failure_rate > 0
    point = TaskPoint(rates, stats["mts_s"], stats["mtf_s"], op["mtn_s"])
    flags = [
        *("--p-success", repr(rates.p_success), "--catch-rate", repr(rates.catch_rate)),
        *("--false-abort-rate", repr(rates.false_abort_rate)),
        *("--undecided-success-rate", repr(rates.undecided_success_rate)),
        *("--undecided-failure-rate", repr(rates.undecided_failure_rate)),
        *("--mts", repr(point.mts_s), "--mtf", repr(point.mtf_s), "--mtn", repr(point.mtn_s)),
    ]
    pre = _json(["makespan", "preemptive", *flags], capsys)
    be = _json(["makespan", "breakeven", *flags], capsys)
    assert list(be["axes"]) == list(AXES)
    for axis, result in be["axes"].items():
        assert result["saving_now_s"] == pytest.approx(pre["saved_s"]), axis
        assert result["range"][0] <= result["value"] <= result["range"][1], axis
    _check_undecided_axis(point, be["axes"]["undecided_rate"])


@pytest.mark.parametrize(
    "shares", [(0.5, 0.01), (0.0, 0.12), (0.3, 0.0)], ids=["successes", "failures", "one"]
)
def test_undecided_axis_with_shares_far_apart(shares: tuple[float, float]) -> None:
    point = TaskPoint(UserRates(0.6, 0.85, 0.05, *shares), 20, 45, 8)
    result = axis_break_even(point, "undecided_rate").as_dict()
    _check_undecided_axis(point, result)
    assert result["verdict"].startswith("pays over the whole range")


def test_undecided_axis_without_undecided_attempts_moves_both_shares_equally() -> None:
    point = TaskPoint(UserRates.symmetric(0.6, 0.85, 0.10, 0.0), 20, 45, 8)
    result = axis_break_even(point, "undecided_rate")
    assert (result.value, result.low, result.high) == pytest.approx((0.0, 0.0, 0.15))
    kw = point.arrays("undecided_rate", 0.15)
    assert kw["undecided_success"] == kw["undecided_failure"] == pytest.approx(0.15)


def test_scores_choice_reproduces_its_cross_validation() -> None:
    traces, ids = traces_from_table(scores_table(50, seed=5), "synthetic")
    assert len(ids) == traces.n == 50
    choice = choose_rule(traces, DEFAULT_THRESHOLDS, np.array([0, 3]), folds=5, seed=2,
                         bootstrap=200)  # fmt: skip
    pooled = grid_makespan(
        choice.oof_code[None], choice.oof_time_s[None], traces.success, traces.duration_s
    )[0]
    assert pooled == pytest.approx(choice.selection.cv_makespan_s)
    assert choice.reactive_s == pytest.approx(
        (1 + traces.success.mean() * traces.duration_s[traces.success].mean()
         + (1 - traces.success.mean()) * traces.duration_s[~traces.success].mean())
        / traces.success.mean()
    )  # fmt: skip


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda t: t.drop(columns="outcome"), r"columns \['outcome'\] missing"),
        (lambda t: t.assign(extra=1), r"\['extra'\] unknown"),
        (lambda t: t.assign(score=t.score.where(t.index != 4, 1.5)), "line 6: score = 1.5"),
        (lambda t: t.assign(outcome=t.outcome.where(t.index != 2, "ok")), "success or failure"),
        (lambda t: t.assign(outcome=t.outcome.where(t.index != 1, "failure")), "differs"),
        (lambda t: pd.concat([t, t.iloc[:1]], ignore_index=True), "contiguous"),
        (lambda t: t.assign(time_s=t.time_s.where(t.index != 3, 0.0)), "goes back"),
    ],
)
def test_scores_file_errors_name_the_problem(edit, message: str, tmp_path: Path) -> None:
    table = pd.DataFrame(
        {
            "attempt": ["a"] * 5 + ["b"] * 5,
            "time_s": [0.0, 1.0, 2.0, 3.0, 4.0] * 2,
            "score": [0.2] * 5 + [0.8] * 5,
            "outcome": ["success"] * 5 + ["failure"] * 5,
            "duration_s": [5.0] * 5 + [6.0] * 5,
        }
    )
    path = tmp_path / "s.csv"
    edit(table).to_csv(path, index=False)
    with pytest.raises(ScoresError, match=message):
        read_scores(path)


def test_threshold_needs_both_outcomes(tmp_path: Path, caplog) -> None:
    table = scores_table(30, seed=0)
    path = tmp_path / "s.csv"
    table[table.outcome == "success"].to_csv(path, index=False)
    assert main(["threshold", str(path)]) == 2
    assert "both outcomes" in caplog.text
