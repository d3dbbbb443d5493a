"""Logging set-up shared by every command (logging, not prints)."""

from __future__ import annotations

import logging


def setup(verbose: int = 0) -> None:
    """Configure the root logger once; `-v` shows debug messages."""
    level = logging.DEBUG if verbose > 0 else logging.INFO
    logging.basicConfig(level=level, format="%(asctime)s %(levelname)s %(name)s: %(message)s")
