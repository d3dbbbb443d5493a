"""Data benchmarks: the preprocess parser against a plain pandas loop over the same files.

`preprocess_vs_pandas_loop`: the whole dataset (821 files) parsed by `build_store`
(pyarrow, validation, contact, detector summary, store assembly) against
`pandas.read_csv` + `pandas.to_datetime(format="ISO8601")` per file, which does less
work (no checks, no detector parsing). Uses data/raw if fetched, else fetches the mirror
into a temporary folder; skipped (no entries) without either. `--tiny`: the first
TINY_FILES files of each experiment, copied into a temporary folder.
"""

from __future__ import annotations

import logging
import shutil
import tempfile
from pathlib import Path
from typing import Any

from benchmarks.common import best_of, entry, sized
from preempt import config
from preempt.data.fetch import Source, fetch, mirror_from_env
from preempt.data.preprocess import Settings, build_store, list_attempt_files
from preempt.paths import PROJECT_ROOT

log = logging.getLogger(__name__)
TINY_FILES = 2


def _pandas_loop(files: list[Path]) -> int:
    import pandas as pd

    rows = 0
    for path in files:
        frame = pd.read_csv(path, header=None)
        frame[0] = pd.to_datetime(frame[0], format="ISO8601", utc=True)
        rows += len(frame)
    return rows


def _subset(raw: Path, experiments: dict[str, str], out: Path) -> Path:
    """A copy of the first TINY_FILES attempt files of each experiment folder under `out`."""
    for folder in experiments.values():
        (out / folder).mkdir(parents=True)
        for path in sorted((raw / folder).glob("*.csv"))[:TINY_FILES]:
            shutil.copy2(path, out / folder / path.name)
    return out


def _measure(raw: Path, data: dict[str, Any], tiny: bool) -> list[dict[str, Any]]:
    settings = Settings.from_params(data)
    with tempfile.TemporaryDirectory(prefix="bench-data-") as tmp:
        raw = _subset(raw, settings.experiments, Path(tmp)) if tiny else raw
        return _compare(raw, settings, repeat=sized(tiny, 3, 1))


def _compare(raw: Path, settings: Settings, repeat: int) -> list[dict[str, Any]]:
    files = [path for _, path, _ in list_attempt_files(raw, settings.experiments)]
    ours = best_of(lambda: build_store(raw, settings), repeat=repeat)
    pandas_s = best_of(lambda: _pandas_loop(files), repeat=1)
    return [entry("preprocess_vs_pandas_loop", ours, "s", baseline=pandas_s, ratio=pandas_s / ours)]


def run(tiny: bool = False) -> list[dict[str, Any]]:
    params = config.load_params(PROJECT_ROOT / "params.yaml")
    data = params["data"]
    raw = PROJECT_ROOT / "data" / "raw"
    if raw.is_dir():
        return _measure(raw, data, tiny)
    mirror = mirror_from_env() or PROJECT_ROOT.parent / "shared" / "datasets"
    if not mirror.is_dir():
        log.warning("bench_data: no data/raw and no mirror; skipped")
        return []
    source = Source.from_params(data["source"])
    source = Source(**{**source.__dict__, "manifest": PROJECT_ROOT / source.manifest})
    with tempfile.TemporaryDirectory() as tmp:
        fetch(source, Path(tmp) / "raw", mirror)
        return _measure(Path(tmp) / "raw", data, tiny)
