"""preempt.progress: a bar on a terminal, rate-limited log lines under `dvc repro`."""

from __future__ import annotations

import logging
import multiprocessing as mp
from collections.abc import Iterator

import pytest

from preempt.progress import duration_text, progress

LOG = logging.getLogger("test.progress")


class Clock:
    """A fake monotonic clock: each reading advances it by `step` seconds."""

    def __init__(self, step: float) -> None:
        self.now, self.step = 0.0, step

    def __call__(self) -> float:
        self.now += self.step
        return self.now


def _lines(caplog: pytest.LogCaptureFixture) -> list[str]:
    return [r.getMessage() for r in caplog.records if r.name == LOG.name]


def _run(items: list[int], caplog: pytest.LogCaptureFixture, **kw: object) -> list[int]:
    caplog.set_level(logging.INFO, logger=LOG.name)
    kw = {"total": len(items), "desc": "collect", "unit": "attempts", "log": LOG, **kw}
    return list(progress(items, tty=False, **kw))  # type: ignore[arg-type]


def test_duration_text_reads_at_a_glance() -> None:
    assert [duration_text(s) for s in (0, 12.4, 60, 130, 1020, 3900)] == [
        "0 s",
        "12 s",
        "1 min",
        "2 min 10 s",
        "17 min",
        "1 h 5 min",
    ]


def test_off_a_terminal_lines_are_rate_limited_with_eta_and_a_final_line(caplog) -> None:
    # the clock is read once at the start and once per item: item k arrives at 10 k s
    items = list(range(12))
    assert _run(items, caplog, clock=Clock(10.0), every_s=30.0) == items
    lines = _lines(caplog)
    assert lines[0] == "collect: 3/12 attempts (25.0%), 30 s elapsed, ETA 1 min 30 s"
    assert lines[1] == "collect: 6/12 attempts (50.0%), 1 min elapsed, ETA 1 min"
    assert len(lines) == 5  # at 3, 6, 9, 12 items, then the final line
    assert lines[-1] == "collect: 12 attempts in 2 min 10 s"


def test_a_fast_loop_logs_only_its_final_line(caplog) -> None:
    assert _run(list(range(100)), caplog, clock=Clock(0.01)) == list(range(100))
    assert _lines(caplog) == ["collect: 100 attempts in 1 s"]


def test_without_a_total_lines_have_no_share_or_eta(caplog) -> None:
    _run([1, 2], caplog, total=None, clock=Clock(40.0))
    assert _lines(caplog)[0] == "collect: 1 attempts, 40 s elapsed"


def test_disabled_is_plain_iteration(caplog) -> None:
    assert _run([1, 2, 3], caplog, enabled=False, clock=Clock(100.0)) == [1, 2, 3]
    assert _lines(caplog) == []


def test_on_a_terminal_a_bar_not_log_lines(caplog, capsys) -> None:
    caplog.set_level(logging.INFO, logger=LOG.name)
    got = list(progress(range(5), 5, "calibration", "attempts", log=LOG, tty=True))
    assert got == list(range(5))
    assert _lines(caplog) == []
    assert "calibration" in capsys.readouterr().err  # tqdm draws on stderr


def test_tty_is_asked_of_stderr_by_default(caplog, monkeypatch) -> None:
    monkeypatch.setattr("sys.stderr.isatty", lambda: False)
    caplog.set_level(logging.INFO, logger=LOG.name)
    list(progress([1], 1, "collect", "attempts", log=LOG, clock=Clock(1.0)))
    assert _lines(caplog) == ["collect: 1 attempts in 2 s"]  # clock read at start, item, end


def _square(x: int) -> int:
    return x * x


def test_results_from_a_worker_pool_keep_their_order(caplog) -> None:
    caplog.set_level(logging.INFO, logger=LOG.name)
    with mp.get_context("fork").Pool(2) as pool:
        results: Iterator[int] = pool.imap(_square, range(6))
        squares = list(progress(results, 6, "pool", "items", log=LOG, every_s=0.0, tty=False))
    assert squares == [x * x for x in range(6)]
    lines = _lines(caplog)
    assert lines[0].startswith("pool: 1/6 items (16.7%), ")
    assert len(lines) == 7 and lines[-1].startswith("pool: 6 items in ")
