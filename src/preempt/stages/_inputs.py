"""A stage's own inputs read as a user's files (issue 28): each problem one line.

`load_store` refuses a store whose files are not regular files before Parquet opens them
and turns `StoreError` (not a `UserError`) into one naming `--store`; `load_model`
refuses a model file that is not a regular file or an `.npz` whose arrays declare more
bytes than they hold (numpy allocates the declared shape before reading: a MemoryError),
wraps the scorer in `preempt.detect.bounded.BoundedScorer` (memory bounded, outputs
finite) and refuses a model whose window or channels differ from params; `load_stats`
reads the experiment statistics through `preempt.readers` (regular, bounded, strict JSON).
"""

from __future__ import annotations

import math
import os
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from preempt import readers
from preempt.analysis.measured import read_stats
from preempt.columns import FT_COLUMNS
from preempt.data.store import ATTEMPTS_FILE, META_FILE, SAMPLES_FILE, Store, StoreError
from preempt.detect.bounded import BoundedScorer
from preempt.detect.scorer import ROCKET_FILE, load_scorer
from preempt.errors import UserError

#: what a store's files are, in messages
_STORE = "a store written by `preempt preprocess` (dvc repro preprocess)"


def load_store(path: Path) -> Store:
    """The store at `path` (`Store.load`), every problem a `UserError` naming `--store`."""
    try:
        if not path.is_dir():
            raise readers.InputFileError(f"{path}: not a folder; give {_STORE}")
        for name in (META_FILE, ATTEMPTS_FILE, SAMPLES_FILE):
            readers.require_regular(path / name, _STORE)
        readers.load_json_object(path / META_FILE, _STORE)
        return Store.load(path)
    except (readers.InputFileError, StoreError) as err:
        raise UserError(f"--store {readers.cut(str(err), 300)}") from None
    except (KeyError, AttributeError) as err:  # a table without the store's columns
        raise UserError(
            f"--store {path}: not {_STORE} ({type(err).__name__}: {readers.cut(str(err), 80)})"
        ) from None


def model_file(path: Path) -> Path:
    """The file `load_scorer` reads for `path` (a folder: its model.pt, else model.npz)."""
    if path.is_dir():
        return path / "model.pt" if (path / "model.pt").is_file() else path / ROCKET_FILE
    if not path.is_file() and path.suffix == ".pt" and (path.parent / ROCKET_FILE).is_file():
        return path.parent / ROCKET_FILE
    return path


def check_npz(path: Path) -> None:
    """Refuse an .npz holding an array whose header declares more bytes than it stores;
    an archive numpy cannot read is left to the loader's own message."""
    try:
        with zipfile.ZipFile(path) as archive:
            for info in archive.infolist():
                with archive.open(info) as member:
                    version = np.lib.format.read_magic(member)
                    if version not in ((1, 0), (2, 0)):
                        continue
                    read = getattr(np.lib.format, f"read_array_header_{version[0]}_0")
                    shape, _, dtype = read(member)
                    declared = math.prod(shape) * dtype.itemsize
                    if declared > info.file_size:
                        raise UserError(
                            f"--model {path}: array {readers.quote(info.filename)} declares "
                            f"{declared:,} bytes but holds {info.file_size:,}; not a file "
                            "`preempt train` writes"
                        )
    except (OSError, ValueError, EOFError, zipfile.BadZipFile):
        return


def load_model(path: Path, params: dict[str, Any]) -> BoundedScorer:
    """The scorer of the model file at `path`, bounded, refused where its window or
    channels are not those of params `data.window` and the F/T columns."""
    target = model_file(path)
    if target.exists():
        try:
            readers.require_regular(target, "a model file of `preempt train`")
        except readers.InputFileError as err:
            raise UserError(f"--model {err}") from None
        if target.suffix == ".npz":
            check_npz(target)
    scorer = BoundedScorer(load_scorer(path))
    window = int(params["data"]["window"])
    if scorer.window != window:
        raise UserError(
            f"--model {path}: the model's window is {scorer.window} samples, params "
            f"data.window is {window}; use a model trained with data.window={window} (or set "
            f"data.window={scorer.window})"
        )
    if scorer.in_channels != len(FT_COLUMNS):
        raise UserError(
            f"--model {path}: the model reads {scorer.in_channels} channels, the store has "
            f"{len(FT_COLUMNS)} ({', '.join(FT_COLUMNS)}); use a model trained on them"
        )
    return scorer


def load_stats(path: Path) -> dict[str, Any] | None:
    """experiment_stats' metrics JSON; None (read_stats' warning) where nothing is there."""
    if not os.path.lexists(path):
        return read_stats(path)
    return readers.load_json_object(path, "the experiment statistics (stage experiment_stats)")
