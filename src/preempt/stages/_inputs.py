"""A stage's own inputs read as a user's files (issue 28): each problem one line.

`load_store` refuses a store whose files are not regular files before Parquet opens them
and turns `StoreError` (not a `UserError`) into one naming `--store`; `load_model` wraps
the scorer in `preempt.detect.bounded.BoundedScorer` (memory bounded, outputs finite)
and refuses a model whose window or channels differ from params; `load_stats` reads the
experiment statistics through `preempt.readers` (regular, bounded, strict JSON).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from preempt import readers
from preempt.analysis.measured import read_stats
from preempt.columns import FT_COLUMNS
from preempt.data.store import ATTEMPTS_FILE, META_FILE, SAMPLES_FILE, Store, StoreError
from preempt.detect.bounded import BoundedScorer
from preempt.detect.scorer import load_scorer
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


def load_model(path: Path, params: dict[str, Any]) -> BoundedScorer:
    """The scorer of the model file at `path`, bounded, refused where its window or
    channels are not those of params `data.window` and the F/T columns."""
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
