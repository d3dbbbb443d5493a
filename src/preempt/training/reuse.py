"""The train stage's fit where it is a zoo model's: the same training, so run once.

`train` (params `model`, `train`) and `zoo_train@NAME` (conf/model/NAME, `zoo.train`,
`zoo.budgets.NAME`) fit with the same code (`preempt.training.run.run_one`). Where the
two compose to the same configuration, the two fits are the same function of the same
inputs and write the same bytes, so the train stage copies zoo_train@NAME's export
instead of fitting again (issue 24). Labels (`train.name`) and resumption
(`train.resume`) name or continue a fit without changing it, so they do not count.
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

#: a zoo_train metrics file is a few kB; anything far larger is not one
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
    return None if a == b else f"{where}: {a!r} here, {b!r} in the zoo's"


def zoo_difference(params: dict[str, Any]) -> str | None:
    """Why the train stage's fit is not zoo_train@`model.name`'s (None: it is the same)."""
    name = str(params["model"].get("name"))
    if name not in (params.get("zoo") or {}).get("models", []):
        return f"model.name: {name!r} is not in zoo.models"
    return first_difference(fit_config(params), fit_config(model_params(params, name)))


def _copy_files(source: Path, target: Path) -> None:
    """`source`'s regular files into the new folder `target` (atomic); nothing else."""
    entries = sorted(source.iterdir())
    odd = [p.name for p in entries if p.is_symlink() or not p.is_file()]
    if odd:
        raise UserError(f"{source}: {odd[0]} is not a regular file; re-run its zoo_train stage")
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
                raise UserError(f"{path}: not a regular file; re-run its zoo_train stage")
            if path.is_file():
                dest = tmp / path.relative_to(source)
                dest.parent.mkdir(parents=True, exist_ok=True)
                shutil.copyfile(path, dest)


def copy_zoo_fit(
    params: dict[str, Any],
    export: Path,
    metrics: Path,
    live: Path | None,
    out_dir: Path,
    metrics_path: Path,
    live_dir: Path | None,
) -> dict[str, Any]:
    """The zoo fit (`export`, its `metrics` file and `live` curves) as the train stage's
    outputs; the metrics name this stage's training and exported files."""
    record = readers.load_json_object(metrics, "zoo_train metrics", METRICS_MAX_BYTES)
    if not isinstance(record.get("exported"), list):
        raise UserError(f"{metrics}: not a zoo_train metrics file; re-run its zoo_train stage")
    record["train"] = params["train"]["name"]
    record["exported"] = [str(out_dir / Path(str(p)).name) for p in record["exported"]]
    if live_dir is not None:  # every output checked before the first is written
        if live is None or not live.is_dir():
            raise UserError(
                f"{live}: no DVCLive curves; re-run the zoo_train stage with --live-dir"
            )
        _clear_emptied(live_dir)
        io.check_output_dir(live_dir)
    _copy_files(export, out_dir)
    if live is not None and live_dir is not None:
        _copy_tree(live, live_dir)
    io.write_json(metrics_path, record)
    return record
