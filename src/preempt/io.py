"""Atomic writes that never destroy what preempt did not write.

Everything is written to a temporary sibling first and moved into place with
`os.replace`, which is atomic on one filesystem: an interrupted stage leaves the old
output or none, never half of one.

An output folder carries the marker file `MARKER` (ignored by DVC, see .dvcignore). An
existing target is replaced only if it is a folder holding the marker, an empty folder,
or a folder the caller was allowed to replace (`force`, the commands' `--force`); a file
or a symlink is never replaced by a folder, and a folder of someone else's files is never
deleted by default. Temporaries are named `.NAME.<pid>.<hex>.tmp` (and `.NAME.<pid>.<hex>.old`
while a folder is swapped), so the next write to NAME can tell a dead run's leftovers from
a running writer's and remove only those.
"""

from __future__ import annotations

import contextlib
import contextvars
import json
import logging
import math
import os
import re
import secrets
import shutil
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import Any

from preempt.errors import UserError

log = logging.getLogger(__name__)

#: the file that marks a folder as preempt's output (so that preempt may replace it)
MARKER = ".preempt-output"
MARKER_CONTENT = {"tool": "preempt", "version": 1}
#: help of the commands' --force
FORCE_HELP = f"replace an existing output folder even without {MARKER} (never a file)"

#: this process's unfinished atomic_dir temporaries: no dead writer's files can be in them
_OPEN_TEMPS: set[Path] = set()

#: folders the running command may replace without the marker (its --force outputs)
_FORCED: contextvars.ContextVar[frozenset[Path]] = contextvars.ContextVar(
    "preempt_forced_outputs", default=frozenset()
)


class OutputError(UserError, RuntimeError):
    """An output preempt refuses to write; the message names the path, why, and what to do."""


class OutputExistsError(OutputError):
    """The output path exists and is not preempt's to replace."""


def _key(path: Path) -> Path:
    return Path(os.path.abspath(path))


def is_marked(path: str | Path) -> bool:
    """Whether `path` is a folder that preempt wrote (it holds a readable marker)."""
    marker = Path(path) / MARKER
    try:
        if marker.is_symlink() or not marker.is_file():
            return False
        content = json.loads(marker.read_text())
    except (OSError, ValueError):
        return False
    return isinstance(content, dict) and content.get("tool") == MARKER_CONTENT["tool"]


def _kind(path: Path) -> str:
    if path.is_symlink():
        return "a symlink"
    return "a file" if path.is_file() else "not a folder"


def _check_creatable(folder: Path, path: Path) -> None:
    """Raise unless `folder` (for output `path`) is, or can be created as, a writable folder."""
    ancestor = folder
    while not ancestor.exists() and not ancestor.is_symlink() and ancestor != ancestor.parent:
        ancestor = ancestor.parent
    if not ancestor.is_dir():
        raise OutputError(f"{path}: {ancestor} is {_kind(ancestor)}: choose another output path")
    if not os.access(ancestor, os.W_OK | os.X_OK):
        raise OutputError(f"{path}: {ancestor} is not writable: choose another output path")


def check_output_dir(path: str | Path, *, force: bool = False) -> None:
    """Raise `OutputError` unless an output folder may be written at `path`.

    Called before the work starts (so a refused output costs nothing) and again before
    the move into place (the target may have appeared meanwhile).
    """
    path = Path(path)
    force = force or _key(path) in _FORCED.get()
    if path.is_symlink() or (path.exists() and not path.is_dir()):
        raise OutputExistsError(
            f"{path}: exists and is {_kind(path)}; preempt never replaces it with a folder: "
            "choose another output folder"
        )
    if path.is_dir() and not (force or is_marked(path) or not any(path.iterdir())):
        raise OutputExistsError(
            f"{path}: a folder preempt did not write (no {MARKER}; a `dvc checkout` copy has "
            "none either) would be replaced: choose another output folder or pass --force"
        )
    _check_creatable(path.parent, path)


def check_output_file(path: str | Path) -> None:
    """Raise `OutputError` unless a file may be written at `path` (a folder is never replaced)."""
    path = Path(path)
    if path.is_dir():
        raise OutputExistsError(f"{path}: is a folder, not a file: choose another output path")
    _check_creatable(path.parent, path)


def check_files_dir(path: str | Path) -> None:
    """Raise `OutputError` unless files may be written into folder `path` (made if missing;
    the folder itself is never replaced, only the named files in it)."""
    _check_creatable(Path(path), Path(path))


def check_output_files(*paths: str | Path | None) -> None:
    """`check_output_file` for each of a command's output files (None: not asked for)."""
    for path in paths:
        if path is not None:
            check_output_file(path)


@contextlib.contextmanager
def output_dirs(*paths: str | Path | None, force: bool = False) -> Iterator[None]:
    """A command's output folders: checked now, before any work; with `force`, `atomic_dir`
    and `reset_dir` may replace them (folders only, never files) until the block ends."""
    chosen = [Path(p) for p in paths if p is not None]
    for path in chosen:
        check_output_dir(path, force=force)
    if not force:
        yield
        return
    token = _FORCED.set(_FORCED.get() | {_key(p) for p in chosen})
    try:
        yield
    finally:
        _FORCED.reset(token)


def check_distinct(outputs: Iterable[str | Path | None], inputs: Iterable[str | Path]) -> None:
    """Raise `OutputError` if an output folder is, or holds, one of the command's inputs."""
    for out in (Path(o) for o in outputs if o is not None):
        for source in (Path(i) for i in inputs):
            if source.resolve().is_relative_to(out.resolve()):
                raise OutputError(
                    f"{out}: would replace the input {source}: choose another output path"
                )


def _temp_pattern(path: Path) -> re.Pattern[str]:
    return re.compile(rf"\.{re.escape(path.name)}\.([0-9]{{1,10}})\.[0-9a-f]{{8}}\.(tmp|old)")


def _temp_name(path: Path, kind: str) -> Path:
    return path.with_name(f".{path.name}.{os.getpid()}.{secrets.token_hex(4)}.{kind}")


def _alive(pid: int) -> bool:
    """Whether process `pid` exists (when unsure, yes: a live writer's files are kept)."""
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OverflowError, ValueError):
        return True
    return True


def _stale(path: Path) -> Iterator[tuple[Path, str]]:
    """(sibling, "tmp" | "old") for each temporary of `path` whose writer has died."""
    pattern = _temp_pattern(path)
    with os.scandir(path.parent) as entries:
        found = [(e.name, m) for e in entries if (m := pattern.fullmatch(e.name))]
    for name, match in found:
        if not _alive(int(match.group(1))):
            yield path.with_name(name), match.group(2)


def _remove_stale(path: Path) -> None:
    """Remove the temporaries a killed writer of `path` left; keep everything else.

    A `.tmp` is a dead writer's unfinished output (a folder or a file). An `.old` is the
    previous output caught mid-swap: if `path` is gone it is put back; otherwise it is
    removed only if it holds the marker (a --force'd folder of someone else is kept).
    """
    for stale, kind in sorted(_stale(path)):
        if stale.is_symlink():
            continue
        if kind == "old" and stale.is_dir() and not path.exists() and not path.is_symlink():
            os.replace(stale, path)
            log.warning("%s: restored from %s (a run was killed while replacing it)", path, stale)
        elif kind == "old" and not is_marked(stale):
            log.warning("%s: left by a killed run and not preempt's; not removed", stale)
        elif stale.is_dir():
            shutil.rmtree(stale, ignore_errors=True)
        else:
            stale.unlink(missing_ok=True)


def _new_temp(path: Path, directory: bool) -> Path:
    """Create a fresh temporary sibling of `path` (a folder or an empty file), private mode
    until `_publish`."""
    for _ in range(100):
        tmp = _temp_name(path, "tmp")
        try:
            if directory:
                tmp.mkdir(mode=0o700)
            else:
                os.close(os.open(tmp, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o600))
        except FileExistsError:
            continue
        return tmp
    raise FileExistsError(f"{path}: no free temporary name")  # pragma: no cover


def _umask() -> int:
    """The process's umask (POSIX has no getter: set and restored at once)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _publish(tmp: Path, directory: bool) -> None:
    """Give a finished temporary the mode a plain create would have had (the umask
    applied): private only while it is written, readable by a team once in place."""
    os.chmod(tmp, (0o777 if directory else 0o666) & ~_umask())


def _mark(directory: Path) -> None:
    (directory / MARKER).write_text(json.dumps(MARKER_CONTENT) + "\n")


@contextlib.contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yield a temporary file path next to `path`; move it to `path` on success."""
    path = Path(path)
    check_output_file(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    if _OPEN_TEMPS.isdisjoint(_key(path).parents):  # a dataset's files: no rescan per file
        _remove_stale(path)
    tmp = _new_temp(path, directory=False)
    try:
        yield tmp
        _publish(tmp, directory=False)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


@contextlib.contextmanager
def atomic_dir(path: str | Path, *, force: bool = False) -> Iterator[Path]:
    """Yield a temporary folder next to `path`; on success mark it as preempt's and put it in
    place of `path`. An existing `path` must be replaceable (`check_output_dir`): checked
    before the caller's work and again before the swap."""
    path = Path(path)
    check_output_dir(path, force=force)
    path.parent.mkdir(parents=True, exist_ok=True)
    _remove_stale(path)
    tmp = _new_temp(path, directory=True)
    _OPEN_TEMPS.add(_key(tmp))
    try:
        yield tmp
        _mark(tmp)
        _publish(tmp, directory=True)
        check_output_dir(path, force=force)
        if path.exists():
            old = _temp_name(path, "old")
            os.replace(path, old)
            os.replace(tmp, path)
            shutil.rmtree(old, ignore_errors=True)
            if old.exists():
                log.warning("%s: the previous output could not be removed entirely", old)
        else:
            os.replace(tmp, path)  # fails, never overwrites, if a non-empty folder appeared
    finally:
        _OPEN_TEMPS.discard(_key(tmp))
        shutil.rmtree(tmp, ignore_errors=True)


def reset_dir(path: str | Path, *, force: bool = False) -> Path:
    """Empty, marked folder `path` for another program to fill (a Hydra sweep dir): the old
    one is removed only if it may be replaced (`check_output_dir`)."""
    path = Path(path)
    check_output_dir(path, force=force)
    if path.exists():
        shutil.rmtree(path)
    path.mkdir(parents=True)
    _mark(path)
    return path


def write_text(path: str | Path, text: str) -> None:
    """Write text atomically."""
    with atomic_path(path) as tmp:
        tmp.write_text(text)


def json_safe(obj: Any) -> Any:
    """`obj` with every non-finite float replaced by None (tuples become lists)."""
    if isinstance(obj, dict):
        return {k: json_safe(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [json_safe(v) for v in obj]
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def write_json(path: str | Path, obj: Any) -> None:
    """Write JSON atomically, indented and with a trailing newline (diff-friendly)."""
    write_text(path, json.dumps(obj, indent=2, allow_nan=False) + "\n")
