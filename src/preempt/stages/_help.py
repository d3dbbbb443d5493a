"""The one --help style of every `preempt` command: descriptions as written, defaults once.

`HelpFormatter` keeps a command's description (and its `Example:`) as written, wraps
argument help, and appends `(default: X)` only where it says something: not on required
flags, flags without a default (None) or switches (False), and not where the help text
already names its default. `cli.py` gives it to every command; subcommands (`preempt
makespan ...`) use it too.
"""

from __future__ import annotations

import argparse


class HelpFormatter(argparse.RawDescriptionHelpFormatter):
    """Descriptions as written; `(default: X)` where a default exists and is not yet said."""

    def _get_help_string(self, action: argparse.Action) -> str | None:
        text = action.help or ""
        silent = (
            action.required
            or action.default is None
            or action.default is False
            or action.default == argparse.SUPPRESS
            or "default" in text
            or not action.option_strings
        )
        return text if silent else f"{text} (default: %(default)s)"
