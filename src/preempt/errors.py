"""The one error type a user sees as a single line (`preempt` exits 2), not a traceback.

Raise a subclass for anything the user can fix: a bad file, flag, key or path. The
message names what is wrong and how to fix it; `preempt.cli.main` prints it alone.
"""

from __future__ import annotations


class UserError(Exception):
    """A mistake in the user's input; its message is the whole report."""
