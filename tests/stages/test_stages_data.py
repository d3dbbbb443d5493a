"""The data stages and tool as commands: every path is required, each --help ends with an example.

What the commands do is tested with the library in tests/data (through `cli.main`).
"""

from __future__ import annotations

import re

import pytest

from preempt import cli

#: command -> a complete argument list (paths need not exist: parsing fails first)
ARGS = {
    "fetch": ["--out", "raw", "--params", "params.yaml"],
    "preprocess": ["--raw", "raw", "--out", "store"],  # no --params: the package's defaults
}


def _without(args: list[str], flag: str) -> list[str]:
    """`args` less `flag` and its value."""
    k = args.index(flag)
    return args[:k] + args[k + 2 :]


@pytest.mark.parametrize(
    ("command", "flag"),
    [(command, flag) for command, args in ARGS.items() for flag in args[::2]],
)
def test_every_path_is_required(
    command: str, flag: str, capsys: pytest.CaptureFixture[str]
) -> None:
    with pytest.raises(SystemExit) as exc:
        cli.main([command, *_without(ARGS[command], flag)])
    assert exc.value.code == 2
    assert f"the following arguments are required: {flag}" in capsys.readouterr().err


def test_validate_requires_a_path(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exc:
        cli.main(["validate"])
    assert exc.value.code == 2
    assert "the following arguments are required: paths" in capsys.readouterr().err


@pytest.mark.parametrize("command", ["fetch", "preprocess", "validate"])
def test_help_ends_with_an_example(command: str, capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        cli.main([command, "--help"])
    description = re.split(r"\n(?:positional arguments|options):", capsys.readouterr().out)[0]
    head, example = description.rstrip().rsplit("\nExample:\n", 1)
    assert head.strip() and f"preempt {command} " in example
