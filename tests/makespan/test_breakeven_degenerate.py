"""`makespan breakeven` on degenerate inputs (issue 28): rounding noise gives no
break-even values, an axis with no room says it cannot move, and every success aborted
is refused in words that name the false-abort rate."""

from __future__ import annotations

import logging

import pytest

from preempt.cli import main
from preempt.makespan.breakeven import AXES, TaskPoint, break_even_all
from preempt.makespan.params import MakespanInputError
from preempt.makespan.rates import UserRates


def _point(catch: float = 0.85, false_abort: float = 0.1, times: float | None = None) -> TaskPoint:
    rates = UserRates.symmetric(0.6, catch, false_abort, 0.0)
    if times is None:
        return TaskPoint(rates, 20, 45, 8)
    return TaskPoint(rates, times, times, times)


def test_times_far_below_the_step_give_no_spurious_break_even() -> None:
    results = break_even_all(_point(times=1e-300))
    assert sum(len(r.break_even) for r in results) == 0
    flat = [r.axis for r in results if r.flat]
    assert {"catch_rate", "false_abort_rate", "p_success"} <= set(flat)
    assert all("within rounding of 0" in r.verdict() for r in results if r.flat)


def test_an_axis_without_room_says_it_cannot_move() -> None:
    undecided = next(r for r in break_even_all(_point(catch=1.0)) if r.axis == "undecided_rate")
    assert undecided.low == undecided.high == 0.0 and undecided.saving_now_s > 0
    assert undecided.verdict().startswith("undecided_rate cannot move from 0")
    assert "preemption pays (+23 s)" in undecided.verdict() and "never" not in undecided.verdict()


def test_every_success_aborted_is_refused_naming_the_false_abort_rate() -> None:
    with pytest.raises(MakespanInputError, match="false-abort rate of 1 aborts every success"):
        _point(false_abort=1.0)


def test_an_ordinary_point_is_unchanged() -> None:
    results = {r.axis: r for r in break_even_all(_point())}
    assert set(results) == set(AXES) and not any(r.flat for r in results.values())
    assert results["catch_rate"].break_even == pytest.approx([0.1608], abs=1e-4)


def test_the_command_says_it_in_one_line(caplog: pytest.LogCaptureFixture) -> None:
    caplog.set_level(logging.ERROR)
    argv = ["makespan", "breakeven", "--p-success", "0.6", "--catch-rate", "0.85"]
    assert main([*argv, "--false-abort-rate", "1", "--mts", "20", "--mtf", "45", "--mtn", "8"]) == 2
    (error,) = [r.getMessage() for r in caplog.records if r.levelno >= logging.ERROR]
    assert "false-abort rate of 1" in error and "success probability" not in error
