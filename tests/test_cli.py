"""Every subcommand answers --help (and so imports cleanly)."""

from __future__ import annotations

import pytest

from preempt import cli


@pytest.mark.parametrize("name", list(cli.COMMANDS))
def test_help(name: str, capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exc:
        cli.main([name, "--help"])
    assert exc.value.code == 0
    assert "usage: preempt" in capsys.readouterr().out


def test_top_level_help_lists_commands(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        cli.main(["--help"])
    out = capsys.readouterr().out
    assert all(name in out for name in cli.COMMANDS)


def test_top_level_help_imports_no_command_module() -> None:
    """`preempt --help` stays fast: no command module, nor pandas/torch/scipy, is imported
    (only the shared help formatter, `preempt.stages._help`, which imports argparse)."""
    import subprocess
    import sys

    code = (
        "import sys; from preempt import cli\n"
        "try:\n    cli.main(['--help'])\nexcept SystemExit:\n    pass\n"
        "heavy = {'pandas', 'torch', 'scipy', 'matplotlib', 'numpy', 'mujoco'}\n"
        "mods = {m for m in sys.modules if m.split('.')[0] in heavy}\n"
        "mods |= {m for m in sys.modules if m.startswith('preempt.') and m not in"
        " ('preempt.cli', 'preempt.log', 'preempt.errors', 'preempt.stages',"
        " 'preempt.stages._help')}\n"
        "print(sorted(mods))\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert done.stdout.strip().splitlines()[-1] == "[]"


def test_an_interrupt_while_a_command_loads_is_one_line(
    monkeypatch: pytest.MonkeyPatch, caplog: pytest.LogCaptureFixture
) -> None:
    def interrupted(name: str) -> None:
        raise KeyboardInterrupt

    monkeypatch.setattr(cli.importlib, "import_module", interrupted)
    assert cli.main(["detect", "--help"]) == 130
    assert "interrupted" in caplog.text
