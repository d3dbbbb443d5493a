"""The shared argparse types: ranges refused in one line, exponent notation for integers."""

from __future__ import annotations

import argparse

import pytest

from preempt.cli import main
from preempt.stages.arguments import MAX_SEED, SEED, integer, real


@pytest.mark.parametrize(
    ("parse", "text", "message"),
    [
        (real(0.0, 1e12, low_open=True), "0", "'0' is not a finite number in (0, 1e12]"),
        (real(0.0, 1.0, high_open=True), "1", "'1' is not a finite number in [0, 1)"),
        (real(0.0, 1.0), "nan", "'nan' is not a finite number in [0, 1]"),
        (real(0.0, 1.0), "abc", "'abc' is not a number; expected one in [0, 1]"),
        (integer(2, 10**8, zero_ok=True), "1", "'1' is not an integer in [2, 1e8] or 0"),
        (integer(100, 10**7), "150.5", "'150.5' is not an integer in [100, 1e7]"),
        (SEED, "-1", "'-1' is not an integer in [0, 9223372036854775807]"),
        (SEED, str(MAX_SEED + 1), "is not an integer in [0, 9223372036854775807]"),
    ],
)
def test_out_of_range_is_one_line_with_the_range(parse, text: str, message: str) -> None:
    with pytest.raises(argparse.ArgumentTypeError) as exc:
        parse(text)
    assert message in str(exc.value)


def test_in_range_values_parse() -> None:
    assert integer(2, 10**8, zero_ok=True)("0") == 0
    assert integer(100, 10**7)("1e3") == 1000
    assert SEED(str(MAX_SEED)) == MAX_SEED
    assert real(0.0, 1.0)("5e-1") == 0.5


def test_collect_refuses_a_negative_seed(capsys) -> None:
    """Issue 12: `preempt collect --seed -1` ended in numpy's traceback."""
    with pytest.raises(SystemExit) as exc:
        main(["collect", "--params", "params.yaml", "--out", "x", "--seed", "-1"])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert "argument --seed: '-1' is not an integer in [0, 9223372036854775807]" in err
    assert "Traceback" not in err
