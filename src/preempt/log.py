"""Logging set-up shared by every command (logging, not prints)."""

from __future__ import annotations

import logging
import warnings

#: loggers whose INFO lines are noise in a stage's log: Lightning's rank-zero messages
#: (its "GPU available" banners and a tip to install a cloud logger, at every fit); `-v`
#: shows them again
QUIET_LOGGERS = ("lightning.pytorch.utilities.rank_zero",)
#: a deprecation raised inside Lightning's own code (twice per fit), nothing a user can act on
QUIET_WARNING = r"`isinstance\(treespec, LeafSpec\)` is deprecated"


def setup(verbose: int = 0) -> None:
    """Configure the root logger once; `-v` shows debug messages and the quiet loggers."""
    level = logging.DEBUG if verbose > 0 else logging.INFO
    logging.basicConfig(level=level, format="%(asctime)s %(levelname)s %(name)s: %(message)s")
    for name in QUIET_LOGGERS:
        logging.getLogger(name).setLevel(logging.WARNING if verbose == 0 else logging.NOTSET)
    warnings.filterwarnings("ignore", message=QUIET_WARNING, category=FutureWarning)
