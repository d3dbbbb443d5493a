"""Rates pasted with six digits (as the operating point writes them) may sum past 1 by
rounding: the calculator rescales them and says so; beyond rounding it refuses, printing
the sum to 12 digits."""

from __future__ import annotations

import pytest

from preempt.cli import main

FLAGS = ["--p-success", "0.5", "--false-abort-rate", "0.1", "--mts", "20", "--mtf", "45"]


def _preemptive(catch: str, undecided: str) -> list[str]:
    rates = ["--catch-rate", catch, "--undecided-failure-rate", undecided, "--mtn", "8"]
    return ["makespan", "preemptive", *FLAGS, *rates]


def test_rounded_rates_are_rescaled_with_a_note(caplog: pytest.LogCaptureFixture) -> None:
    assert main(_preemptive("0.00826446", "0.991736")) == 0
    assert "= 1.000000460000: rates rounded when written, rescaled" in caplog.text


def test_rates_past_rounding_are_refused_with_their_sum(caplog: pytest.LogCaptureFixture) -> None:
    assert main(_preemptive("0.01", "0.991736")) == 2
    assert "= 1.001736000000 > 1 by more than rounding" in caplog.text


def test_exact_rates_give_no_note(caplog: pytest.LogCaptureFixture) -> None:
    assert main(_preemptive("0.25", "0.75")) == 0
    assert "rescaled" not in caplog.text
