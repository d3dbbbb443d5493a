"""Outputs are private only while written: in place they have the mode the umask gives a
plain file or folder, so a teammate on the same machine can read them."""

from __future__ import annotations

import os
import stat
from pathlib import Path

import pytest

from preempt import io


@pytest.fixture(params=[0o022, 0o077, 0o002])
def umask(request: pytest.FixtureRequest):
    before = os.umask(request.param)
    yield request.param
    os.umask(before)


def _mode(path: Path) -> int:
    return stat.S_IMODE(path.stat().st_mode)


def test_a_written_file_takes_the_umask(umask: int, tmp_path: Path) -> None:
    io.write_json(tmp_path / "m.json", {"a": 1})
    assert _mode(tmp_path / "m.json") == 0o666 & ~umask


def test_a_written_folder_takes_the_umask(umask: int, tmp_path: Path) -> None:
    with io.atomic_dir(tmp_path / "out") as tmp:
        assert _mode(tmp) == 0o700  # private while it is written
        (tmp / "model.pt").write_bytes(b"x")
    assert _mode(tmp_path / "out") == 0o777 & ~umask
    assert os.umask(umask) == umask  # and the process's umask is left as it was
