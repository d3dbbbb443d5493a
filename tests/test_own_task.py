"""The own-task story end to end from the command line only, and its parts' contracts.

rates -> makespan -> break-even -> threshold from a synthetic scores file, without and
with a session column -> the decision, every step through `preempt.cli.main` with --json,
each answer checked against the one before it; then the rates conversion, the break-even
roots, the scores reader and the threshold choice by session.
"""

from __future__ import annotations

import dataclasses
import json
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from own_task_data import scores_csv, scores_sessions_csv, scores_sessions_table, scores_table

from preempt.analysis.select import cross_validate, crossing_grid, grid_makespan
from preempt.analysis.threshold import (
    DEFAULT_THRESHOLDS,
    GAP_REPORT,
    GAP_ROW,
    ScoresError,
    bootstrap_weights,
    choose_rule,
    make_folds,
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
    assert rule["sessions"] == 0 and rule["per_session"] is rule["between_sessions_s"] is None
    assert GAP_ROW in rule["caveat"] and "within that session only" in rule["caveat"]
    # 3b. the same task over three sessions: folds of whole sessions, each session's value
    by_day = tmp_path / "scores_sessions.csv"
    by_day.write_text(scores_sessions_csv(20, seed=4))
    day_counts = tmp_path / "day_counts.yaml"
    days = _json(["threshold", str(by_day), "--counts", str(day_counts)], capsys)
    assert days["cross_validation"] == "leave-one-session-out CV over 3 sessions"
    assert days["folds"] == days["sessions"] == 3 and days["bootstrap"].endswith("each session")
    per = days["per_session"]
    assert [r["attempts"] for r in per] == [20, 20, 20] and [r["fold"] for r in per] == [0, 1, 2]
    values = [r["makespan_s"] for r in per]
    spread = days["between_sessions_s"]
    assert (spread["min"], spread["max"]) == (min(values), max(values))
    assert spread["sd"] == pytest.approx(np.std(values, ddof=1))
    day_observed = _json(["makespan", "observed", str(day_counts), "--step-s", "1"], capsys)
    assert day_observed["derived_s"] == pytest.approx(days["predicted_makespan_s"], rel=1e-9)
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
    scores = traces_from_table(scores_table(50, seed=5), "synthetic")
    traces = scores.traces
    assert len(scores.ids) == traces.n == 50 and scores.session is None
    choice = choose_rule(traces, DEFAULT_THRESHOLDS, np.array([0, 3]), folds=5, seed=2,
                         bootstrap=200)  # fmt: skip
    pooled = grid_makespan(
        choice.oof_code[None], choice.oof_time_s[None], traces.success, traces.duration_s
    )[0]
    assert pooled == pytest.approx(choice.selection.cv_makespan_s)
    # without sessions the folds and the choice are the zoo's (`select.cross_validate`)
    grid = crossing_grid(traces, DEFAULT_THRESHOLDS, np.array([0, 3]))
    zoo = cross_validate(grid, traces.success, traces.duration_s, 5, 2)
    assert choice.selection.fold_rules == zoo.fold_rules
    assert choice.selection.cv_makespan_s == pytest.approx(zoo.cv_makespan_s)
    assert choice.selection.fold_makespans_s == pytest.approx(zoo.fold_makespans_s)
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
        (
            lambda t: t.assign(session=["d1"] * 4 + ["d2"] + ["d1"] * 5),
            "line 6: session differs between rows of one attempt; give every row of an "
            "attempt the session of its first row",
        ),
        (lambda t: t.assign(session=["d1"] * 9 + [None]), "line 11: session is empty; give"),
        (lambda t: t.assign(session=["d1"] * 2 + ["  "] + ["d1"] * 7), "line 4: session is empty"),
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
    with pytest.raises(ScoresError, match=message) as raised:
        read_scores(path)
    assert str(raised.value).startswith(f"{path}: ") and "\n" not in str(raised.value)


def test_threshold_needs_both_outcomes(tmp_path: Path, caplog) -> None:
    table = scores_table(30, seed=0)
    path = tmp_path / "s.csv"
    table[table.outcome == "success"].to_csv(path, index=False)
    assert main(["threshold", str(path)]) == 2
    assert "both outcomes" in caplog.text


#: two sessions of a hand-made classifier: at θ 0.7 session A is TP, FN, TN, NCF and B is
#: NCS, TP, TN (a score < 0.3 is positive, > 0.7 negative, the step's time_s its time)
TINY = """attempt,time_s,score,outcome,duration_s,session
a1,0,0.5,success,10,A
a1,1,0.2,success,10,A
a1,2,0.2,success,10,A
a2,0,0.5,success,12,A
a2,1,0.5,success,12,A
a2,2,0.9,success,12,A
a3,0,0.5,failure,30,A
a3,1,0.95,failure,30,A
a4,0,0.5,failure,20,A
a4,1,0.5,failure,20,A
b1,0,0.5,success,8, B
b1,1,0.5,success,8,B
b2,0,0.1,success,6,B
b3,0,0.5,failure,40,B
b3,5,0.8,failure,40,B
b3,6,0.8,failure,40,B
"""


def _eq1(tp: int, fn: int, tn: int, fp: int, ncs: int, ncf: int, mts: float, mtf: float,
         mtn: float) -> float:  # fmt: skip
    """Eq. 1, derived chain, 1 s step, from counts: the paper's equation written out."""
    n = tp + fn + tn + fp + ncs + ncf
    return (1 + mts * (tp + ncs) / n + mtn * (fn + tn) / n + mtf * (fp + ncf) / n) / (
        (tp + ncs) / n
    )


def test_per_session_makespans_are_each_sessions_own_eq1(tmp_path: Path) -> None:
    path = tmp_path / "tiny.csv"
    path.write_text(TINY)
    scores = read_scores(path)
    assert scores.ids == ["a1", "a2", "a3", "a4", "b1", "b2", "b3"]
    assert list(scores.session) == ["A"] * 4 + ["B"] * 3  # " B" is B
    choice = choose_rule(scores.traces, np.array([0.7]), np.array([0]), folds=5, seed=0,
                         bootstrap=200, session=scores.session)  # fmt: skip
    a, b = choice.sessions
    assert (a.name, a.attempts, a.successes, a.fold) == ("A", 4, 2, 0)
    assert (b.name, b.attempts, b.successes, b.fold) == ("B", 3, 2, 1)
    assert a.makespan_s == pytest.approx(_eq1(1, 1, 1, 0, 0, 1, mts=11, mtf=25, mtn=1.5))
    assert a.makespan_s == pytest.approx(43.0)
    assert b.makespan_s == pytest.approx(_eq1(1, 0, 1, 0, 1, 0, mts=7, mtf=40, mtn=5))
    assert b.makespan_s == pytest.approx(11.0)
    assert (a.reactive_s, b.reactive_s) == pytest.approx(((1 + 5.5 + 12.5) / 0.5, 28.5))
    pooled = _eq1(2, 1, 2, 0, 1, 1, mts=(10 + 12 + 8 + 6) / 4, mtf=30, mtn=(2 + 1 + 5) / 3)
    assert choice.selection.cv_makespan_s == pytest.approx(pooled)
    out = choice.as_dict()
    assert out["folds"] == out["sessions"] == 2
    assert out["between_sessions_s"] == pytest.approx(
        {"min": 11.0, "max": 43.0, "sd": 32 / np.sqrt(2), "defined_sessions": 2}
    )
    assert out["per_session"][0]["rule"] == {"threshold": 0.7, "start_offset_rows": 0}


def _flipped(traces, mask: np.ndarray):
    return dataclasses.replace(traces, success=np.where(mask, ~traces.success, traces.success))


def test_a_sessions_rule_is_chosen_without_it() -> None:
    """Flipping every outcome of one session changes the rules chosen with it (the other
    sessions') and not the one chosen for it: no fold mixes sessions."""
    scores = traces_from_table(scores_sessions_table(20, seed=4), "synthetic")
    first = scores.session == scores.session[0]
    kw = {"folds": 5, "seed": 0, "bootstrap": 100, "session": scores.session}
    offsets = np.array([0, 4])
    before = choose_rule(scores.traces, DEFAULT_THRESHOLDS, offsets, **kw)
    after = choose_rule(_flipped(scores.traces, first), DEFAULT_THRESHOLDS, offsets, **kw)
    assert before.sessions[0].rule == after.sessions[0].rule
    assert [r.rule for r in before.sessions[1:]] != [r.rule for r in after.sessions[1:]]
    assert (before.cv_folds.fold == after.cv_folds.fold).all()
    # the zoo's stratified folds mix sessions: there the same flip moves that session's rule
    pooled = {"folds": 3, "seed": 0, "bootstrap": 100}
    mixed = choose_rule(scores.traces, DEFAULT_THRESHOLDS, offsets, **pooled)
    flipped = choose_rule(_flipped(scores.traces, first), DEFAULT_THRESHOLDS, offsets, **pooled)
    assert mixed.selection.fold_rules != flipped.selection.fold_rules


def test_folds_are_whole_sessions() -> None:
    success = np.arange(40) % 3 != 0
    three = np.repeat(["x", "y", "z"], [10, 20, 10])
    folds = make_folds(success, three, folds=5, seed=1)
    assert folds.count == 3 and folds.names == ("x", "y", "z")
    assert (folds.fold == np.repeat([0, 1, 2], [10, 20, 10])).all()
    seven = np.repeat([f"d{i}" for i in range(7)], 6)[: success.size]
    grouped = [make_folds(success, seven, folds=3, seed=seed) for seed in (0, 0, 1)]
    for g in grouped:
        assert g.count == 3 and g.describe() == "CV over 7 sessions in 3 folds"
        per_session = {s: set(g.fold[seven == s]) for s in set(seven)}
        assert all(len(f) == 1 for f in per_session.values())  # a session is in one fold
        assert sorted(np.bincount([f.pop() for f in per_session.values()])) == [2, 2, 3]
    assert (grouped[0].fold == grouped[1].fold).all()  # seeded
    assert not (grouped[0].fold == grouped[2].fold).all()
    one = make_folds(success, np.full(success.size, "x"), folds=4, seed=2)
    assert one.count == 4 and not one.by_session and one.describe() == "4-fold CV"


def test_the_bootstrap_resamples_within_sessions() -> None:
    session = np.repeat([0, 1, 2], [5, 9, 3])
    weights = bootstrap_weights(session, 50, seed=3)
    for g, size in enumerate((5, 9, 3)):
        assert (weights[:, session == g].sum(axis=1) == size).all()
    assert (weights == bootstrap_weights(session, 50, seed=3)).all()
    assert not (weights == bootstrap_weights(session, 50, seed=4)).all()
    plain = np.random.default_rng(3).integers(0, 17, (50, 17))  # one session: over attempts
    expected = np.stack([np.bincount(row, minlength=17) for row in plain])
    assert (bootstrap_weights(np.zeros(17, dtype=np.int64), 50, seed=3) == expected).all()


def test_a_session_without_other_successes_is_refused(tmp_path: Path) -> None:
    table = scores_sessions_table(10, seed=1)
    later = table.session != table.session.iloc[0]
    table.loc[later, "outcome"] = "failure"
    scores = traces_from_table(table, "synthetic")
    with pytest.raises(ScoresError, match="the sessions other than 2024-05-01 hold no success"):
        choose_rule(scores.traces, DEFAULT_THRESHOLDS, np.array([0]), folds=5, seed=0,
                    session=scores.session)  # fmt: skip


@pytest.mark.parametrize("session", [None, "2024-05-01"], ids=["no column", "one session"])
def test_one_session_says_what_its_interval_covers(
    session: str | None, tmp_path: Path, capsys
) -> None:
    path = tmp_path / "s.csv"
    table = scores_table(40, seed=2)
    (table if session is None else table.assign(session=session)).to_csv(path, index=False)
    assert main(["threshold", str(path), "--bootstrap", "200"]) == 0
    words = capsys.readouterr().out
    caveat = [line for line in words.splitlines() if line.startswith("caveat: ")]
    assert len(caveat) == 1
    said = " ".join(words.split())
    assert "the interval holds within that session only" in said
    assert "a later session may differ by more than the interval" in said
    assert f"training day's cross-validated makespan was too optimistic for later days " \
        f"({GAP_REPORT}, row {GAP_ROW})" in said  # fmt: skip
    assert ("Without a session column" if session is None else "session '2024-05-01'") in said
    assert not re.search(r"optimistic[^(]*\d", said)  # no measured number in the message
    out = _json(["threshold", str(path), "--bootstrap", "200"], capsys)
    assert out["sessions"] == (0 if session is None else 1)
    assert out["per_session"] is None and out["between_sessions_s"] is None
    assert out["cross_validation"] == "5-fold CV" and out["bootstrap"] == "attempts"


def test_sessions_are_printed_with_their_spread(tmp_path: Path, capsys) -> None:
    path = tmp_path / "s.csv"
    path.write_text(scores_sessions_csv(20, seed=4))
    out = _json(["threshold", str(path), "--bootstrap", "200"], capsys)
    assert main(["threshold", str(path), "--bootstrap", "200"]) == 0
    lines = capsys.readouterr().out.splitlines()
    (per,) = [line for line in lines if line.startswith("per session (out of fold")]
    for r in out["per_session"]:
        assert f"{r['session']} {r['makespan_s']:.2f} s ({r['attempts']} attempts)" in per
    (between,) = [line for line in lines if line.startswith("between sessions: ")]
    spread = out["between_sessions_s"]
    assert f"{spread['min']:.2f} .. {spread['max']:.2f} s, SD {spread['sd']:.2f} s" in between
    assert "covers these sessions, not a new one" in between
    assert not any(line.startswith("caveat: ") for line in lines)


def test_more_sessions_than_folds_are_grouped_and_listed_in_short(tmp_path: Path, capsys) -> None:
    days = [scores_table(8, seed=i).assign(session=f"day{i}") for i in range(8)]
    table = pd.concat(days, ignore_index=True)
    table["attempt"] = table["session"] + "/" + table["attempt"]
    path = tmp_path / "s.csv"
    table.to_csv(path, index=False)
    argv = ["threshold", str(path), "--folds", "3", "--bootstrap", "200"]
    out = _json(argv, capsys)
    assert out["cross_validation"] == "CV over 8 sessions in 3 folds" and out["folds"] == 3
    assert len(out["per_session"]) == 8 and {r["fold"] for r in out["per_session"]} == {0, 1, 2}
    plot = tmp_path / "curve.png"
    assert main([*argv, "--plot", str(plot)]) == 0
    (per,) = [line for line in capsys.readouterr().out.splitlines() if line.startswith("per ")]
    assert "day5" in per and "day6" not in per and per.endswith("; 2 more in --json")
    assert plot.stat().st_size > 10_000


def test_long_session_names_are_cut_in_messages_and_words(tmp_path: Path, capsys) -> None:
    """A session name of any length is quoted in short (issue 28: long values in messages);
    --json keeps it whole."""
    table = scores_sessions_table(10, seed=1)
    first = table.session == table.session.iloc[0]
    table.loc[first, "session"] = "x" * 5000
    path = tmp_path / "s.csv"
    table.to_csv(path, index=False)
    assert main(["threshold", str(path), "--bootstrap", "200"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert max(len(line) for line in lines) < 400 and any("xxx..." in line for line in lines)
    out = _json(["threshold", str(path), "--bootstrap", "200"], capsys)
    assert out["per_session"][0]["session"] == "x" * 5000
    table.loc[~first, "outcome"] = "failure"
    scores = traces_from_table(table, "synthetic")
    with pytest.raises(ScoresError) as err:
        choose_rule(scores.traces, DEFAULT_THRESHOLDS, np.array([0]), folds=5, seed=0,
                    session=scores.session)  # fmt: skip
    assert len(str(err.value)) < 300 and "xxx..." in str(err.value)
