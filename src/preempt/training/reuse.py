"""A zoo model's fit where it is the train stage's: the same training, so run once.

`train` (params `model`, `train`) and `zoo_train@NAME` (conf/model/NAME, `zoo.train`,
`zoo.budgets.NAME`) fit with the same code (`preempt.training.run.run_one`). Where the
two compose to the same configuration, the two fits are the same function of the same
inputs and write the same bytes, so zoo_train@NAME copies the train stage's export
instead of fitting again (issue 24, decision 0044). The copy goes this way round so that
an experiment on `train` alone (`dvc exp run -S train=ci train`) never waits for the zoo.
Labels (`train.name`) and resumption (`train.resume`) name or continue a fit without
changing it, so they do not count.
"""

from __future__ import annotations

import shutil
from pathlib import Path
from typing import Any

from preempt import io, readers
from preempt.errors import UserError
from preempt.training.zoo_params import model_params

#: train-section keys that do not change a fit: its label and whether it resumes
NOT_THE_FIT = frozenset({"name", "resume"})

#: a train metrics file is a few kB; anything far larger is not one
METRICS_MAX_BYTES = 1 << 20


def fit_config(params: dict[str, Any]) -> dict[str, Any]:
    """What a fit of `run_one` is a function of, besides the data and the code."""
    train = {k: v for k, v in params["train"].items() if k not in NOT_THE_FIT}
    return {
        "model": params["model"],
        "train": train,
        "data.window": params["data"]["window"],
        "seed": params["seed"],
    }


def first_difference(a: Any, b: Any, where: str = "") -> str | None:
    """The first dotted key at which `a` and `b` differ, with both values; None if equal."""
    if isinstance(a, dict) and isinstance(b, dict):
        for key in sorted(a.keys() | b.keys(), key=str):
            found = first_difference(a.get(key), b.get(key), f"{where}.{key}" if where else key)
            if found is not None:
                return found
        return None
    return None if a == b else f"{where}: {a!r} in the zoo's, {b!r} in the train stage's"


def train_difference(params: dict[str, Any], name: str) -> str | None:
    """Why zoo_train@`name`'s fit is not the train stage's (None: it is the same)."""
    trained = params["model"].get("name")
    if trained != name:
        return f"model.name: the train stage fits {trained!r}, not {name!r}"
    return first_difference(fit_config(model_params(params, name)), fit_config(params))


def _copy_files(source: Path, target: Path) -> None:
    """`source`'s regular files into the new folder `target` (atomic); nothing else."""
    entries = sorted(source.iterdir())
    odd = [p.name for p in entries if p.is_symlink() or not p.is_file()]
    if odd:
        raise UserError(f"{source}: {odd[0]} is not a regular file; re-run the train stage")
    with io.atomic_dir(target) as tmp:
        for path in entries:
            shutil.copyfile(path, tmp / path.name)


def _clear_emptied(target: Path) -> None:
    """Remove `target` if it holds folders and no file: what `dvc repro` leaves of a curves
    folder whose files it declares as outputs (DVCLive writes no marker). Anything else
    is left for `io.atomic_dir` to judge."""
    if target.is_symlink() or not target.is_dir():
        return
    inside = list(target.rglob("*"))
    if all(p.is_dir() and not p.is_symlink() for p in inside):
        shutil.rmtree(target)


def _copy_tree(source: Path, target: Path) -> None:
    """`source`'s tree of regular files as the new folder `target` (atomic)."""
    with io.atomic_dir(target) as tmp:
        for path in sorted(source.rglob("*")):
            if path.is_symlink() or not (path.is_file() or path.is_dir()):
                raise UserError(f"{path}: not a regular file; re-run the train stage")
            if path.is_file():
                dest = tmp / path.relative_to(source)
                dest.parent.mkdir(parents=True, exist_ok=True)
                shutil.copyfile(path, dest)


def copy_train_fit(
    eff: dict[str, Any],
    export: Path,
    metrics: Path,
    live: Path | None,
    out_dir: Path,
    metrics_path: Path,
    live_dir: Path | None,
) -> dict[str, Any]:
    """The train stage's fit (`export`, its `metrics` file and `live` curves) as the zoo
    model's outputs; the metrics name the zoo's training (`eff`) and exported files."""
    record = readers.load_json_object(metrics, "train metrics", METRICS_MAX_BYTES)
    if not isinstance(record.get("exported"), list):
        raise UserError(f"{metrics}: not a train metrics file; re-run the train stage")
    record["train"] = eff["train"]["name"]
    record["exported"] = [str(out_dir / Path(str(p)).name) for p in record["exported"]]
    if live_dir is not None:  # every output checked before the first is written
        if live is None or not live.is_dir():
            raise UserError(f"{live}: no DVCLive curves; re-run the train stage with --live-dir")
        _clear_emptied(live_dir)
        io.check_output_dir(live_dir)
    _copy_files(export, out_dir)
    if live is not None and live_dir is not None:
        _copy_tree(live, live_dir)
    io.write_json(metrics_path, record)
    return record
