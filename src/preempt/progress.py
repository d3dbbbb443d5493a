"""Progress of long loops that a log file keeps: a bar on a terminal, log lines otherwise.

Why: under `dvc repro` stderr is not a terminal, so a tqdm bar is either garbage in the
log or (with `--no-progress`) nothing at all, and an hour-long stage looks hung. Off a
terminal the loop logs one INFO line at most every `every_s` seconds (done, share,
elapsed, ETA) and a final line with the total time. Works on any iterable, including
results arriving from a worker pool (`pool.imap`).
"""

from __future__ import annotations

import logging
import sys
import time
from collections.abc import Callable, Iterable, Iterator
from typing import TypeVar

from tqdm import tqdm

__all__ = ["duration_text", "progress"]

T = TypeVar("T")

_log = logging.getLogger(__name__)


def duration_text(seconds: float) -> str:
    """A duration a person reads at a glance: '12 s', '2 min 10 s', '1 h 5 min'."""
    s = max(0, round(seconds))
    if s < 60:
        return f"{s} s"
    if s < 3600:
        return f"{s // 60} min {s % 60} s" if s % 60 else f"{s // 60} min"
    return f"{s // 3600} h {s % 3600 // 60} min"


def _status(done: int, total: int | None, desc: str, unit: str, elapsed: float) -> str:
    """One periodic line: 'collect: 40/370 attempts (10.8%), 2 min 10 s elapsed, ETA 17 min'."""
    if not total:
        return f"{desc}: {done} {unit}, {duration_text(elapsed)} elapsed"
    line = f"{desc}: {done}/{total} {unit} ({100 * done / total:.1f}%)"
    line += f", {duration_text(elapsed)} elapsed"
    if done > 0:
        line += f", ETA {duration_text(elapsed / done * max(0, total - done))}"
    return line


def progress(
    iterable: Iterable[T],
    total: int | None,
    desc: str,
    unit: str,
    enabled: bool = True,
    log: logging.Logger | None = None,
    every_s: float = 30.0,
    clock: Callable[[], float] = time.monotonic,
    tty: bool | None = None,
) -> Iterator[T]:
    """Yield `iterable`'s items, showing progress: a bar on a TTY, else rate-limited log lines.

    `tty` None asks `sys.stderr.isatty()`; `clock` is injectable so tests need no sleeps.
    Disabled, it is plain iteration. The final line comes only if the loop runs out.
    """
    if not enabled:
        yield from iterable
        return
    if sys.stderr.isatty() if tty is None else tty:
        yield from tqdm(iterable, total=total, desc=desc, unit=unit, leave=False)
        return
    logger = _log if log is None else log
    start = last = clock()
    done = 0
    for item in iterable:
        done += 1
        now = clock()
        if now - last >= every_s:
            logger.info("%s", _status(done, total, desc, unit, now - start))
            last = now
        yield item
    logger.info("%s: %d %s in %s", desc, done, unit, duration_text(clock() - start))
