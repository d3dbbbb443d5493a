"""Rounded rates: rescaled within 1e-6 of summing to 1 (and said so), refused beyond."""

from __future__ import annotations

import pytest

from preempt.makespan.params import MakespanInputError
from preempt.makespan.rounding import rest, shares_of


def test_rates_that_sum_to_at_most_one_are_untouched() -> None:
    rates = {"catch_rate": 0.85, "undecided_failure_rate": 0.05}
    assert shares_of("failure", rates) == (rates, None)
    assert rest(rates) == pytest.approx(0.10)


def test_six_digit_rates_past_one_are_rescaled_and_said_so() -> None:
    # the operating point of a CI-sized training, each rate written with 6 digits
    rates = {"catch_rate": 0.991736, "undecided_failure_rate": 0.00826446}
    scaled, note = shares_of("failure", rates)
    assert sum(scaled.values()) == pytest.approx(1.0, abs=1e-15)
    assert scaled["catch_rate"] == pytest.approx(0.991736 / 1.00000046)
    assert note is not None and "= 1.000000460000" in note and "rescaled" in note
    assert rest(scaled) == 0.0


def test_rates_past_one_by_more_than_rounding_are_refused() -> None:
    rates = {"false_abort_rate": 0.3, "undecided_success_rate": 0.700002}
    with pytest.raises(MakespanInputError) as caught:
        shares_of("success", rates)
    message = str(caught.value)
    assert message.startswith("false_abort_rate + undecided_success_rate = 1.000002000000 > 1")
    assert "end in success" in message
