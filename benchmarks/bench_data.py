"""Data benchmarks: the preprocess parser against a plain pandas loop over the same files.

`preprocess_vs_pandas_loop`: the whole dataset (821 files) parsed by `build_store`
(pyarrow, validation, contact, detector summary, store assembly) against
`pandas.read_csv` + `pandas.to_datetime(format="ISO8601")` per file, which does less
work (no checks, no detector parsing). Uses data/raw if fetched, else fetches the mirror
into a temporary folder; skipped (no entries) without either.
"""

from __future__ import annotations

import logging
import tempfile
from pathlib import Path
from typing import Any

from benchmarks.common import best_of, entry
from preempt import config
from preempt.data.fetch import Source, fetch, mirror_from_env
from preempt.data.preprocess import Settings, build_store, list_attempt_files
from preempt.paths import PROJECT_ROOT

log = logging.getLogger(__name__)


def _pandas_loop(files: list[Path]) -> int:
    import pandas as pd

    rows = 0
    for path in files:
        frame = pd.read_csv(path, header=None)
        frame[0] = pd.to_datetime(frame[0], format="ISO8601", utc=True)
        rows += len(frame)
    return rows


def _measure(raw: Path, data: dict[str, Any]) -> list[dict[str, Any]]:
    settings = Settings.from_params(data)
    files = [path for _, path, _ in list_attempt_files(raw, settings.experiments)]
    ours = best_of(lambda: build_store(raw, settings), repeat=3)
    pandas_s = best_of(lambda: _pandas_loop(files), repeat=1)
    return [entry("preprocess_vs_pandas_loop", ours, "s", baseline=pandas_s, ratio=pandas_s / ours)]


def run() -> list[dict[str, Any]]:
    params = config.load_params(PROJECT_ROOT / "params.yaml")
    data = params["data"]
    raw = PROJECT_ROOT / "data" / "raw"
    if raw.is_dir():
        return _measure(raw, data)
    mirror = mirror_from_env() or PROJECT_ROOT.parent / "shared" / "datasets"
    if not mirror.is_dir():
        log.warning("bench_data: no data/raw and no mirror; skipped")
        return []
    source = Source.from_params(data["source"])
    source = Source(**{**source.__dict__, "manifest": PROJECT_ROOT / source.manifest})
    with tempfile.TemporaryDirectory() as tmp:
        fetch(source, Path(tmp) / "raw", mirror)
        return _measure(Path(tmp) / "raw", data)
