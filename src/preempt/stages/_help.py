"""The one --help and error style of every `preempt` command.

`HelpFormatter` keeps a command's description (and its `Example:`) as written, wraps
argument help, and appends `(default: X)` only where it says something: not on required
flags, flags without a default (None) or switches (False), and not where the help text
already names its default.

`CommandParser` is the parser of `preempt` and, since argparse builds subparsers of the
parent's class, of every command and subcommand (`preempt makespan preemptive`). It
refuses abbreviations (`--catch` is not `--catch-rate`: a prefix that is accepted today
becomes ambiguous when a flag is added), and a parser refuses an argument it does not
know itself, naming the nearest valid option and printing its own usage: argparse alone
hands a subcommand's unknown options to the top-level parser, whose usage and
"required: --p-success" do not say that `--p-sucess` was a typo.
"""

from __future__ import annotations

import argparse
import difflib
import re
import sys
from collections.abc import Sequence
from typing import Any, NoReturn

_INVALID_CHOICE = re.compile(r"invalid choice: '(?P<word>[^']*)' \(choose from (?P<choices>.*)\)")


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


def nearest(word: str, candidates: Sequence[str]) -> str | None:
    """The candidate `word` most likely meant: the one it abbreviates, else the closest."""
    prefixed = [c for c in candidates if c.startswith(word)]
    if len(prefixed) == 1:
        return prefixed[0]
    close = difflib.get_close_matches(word, prefixed or candidates, n=1, cutoff=0.6)
    return close[0] if close else None


def _is_number(token: str) -> bool:
    try:
        float(token)
    except ValueError:
        return False
    return True


class CommandParser(argparse.ArgumentParser):
    """An argument parser without abbreviations whose errors name the fix (see above)."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        kwargs.setdefault("allow_abbrev", False)
        super().__init__(*args, **kwargs)
        self._words: list[str] = []

    def parse_known_args(
        self, args: Sequence[str] | None = None, namespace: argparse.Namespace | None = None
    ) -> tuple[argparse.Namespace, list[str]]:
        """Parse, refusing here (with this parser's usage) what this parser does not know."""
        self._words = list(sys.argv[1:] if args is None else args)
        parsed, extras = super().parse_known_args(self._words, namespace)
        if extras:
            self.error(self._unknown(extras) or f"unrecognized arguments: {' '.join(extras)}")
        return parsed, extras

    def _unknown(self, words: Sequence[str]) -> str | None:
        """'unknown option X; did you mean Y?' for the first option in `words` not ours."""
        if "--" in words:
            words = words[: list(words).index("--")]
        known = sorted(self._option_string_actions)
        for word in words:
            flag = word.split("=", 1)[0]
            if len(flag) < 2 or not flag.startswith("-") or _is_number(word):
                continue
            if flag in known or (not flag.startswith("--") and flag[:2] in known):
                continue  # a known flag, or a short one with its value attached (-v2, -vv)
            guess = nearest(flag, [k for k in known if k.startswith("--")] or known)
            fix = f"did you mean {guess}?" if guess else f"see `{self.prog} --help`"
            return f"unknown option {flag}; {fix}"
        return None

    def error(self, message: str) -> NoReturn:
        """This parser's usage, then one line: the typo and its fix where one is known."""
        choice = _INVALID_CHOICE.search(message)
        if choice:
            choices = re.findall(r"'([^']*)'", choice["choices"])
            guess = nearest(choice["word"], choices)
            if guess:
                message = f"{message}; did you mean {guess}?"
        else:
            message = self._unknown(self._words) or message
        self.print_usage(sys.stderr)
        self.exit(2, f"{self.prog}: error: {message}\n")
