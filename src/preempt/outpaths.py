"""One check of a command's output paths, against its inputs and one another, before any work.

Why: `preempt.io` decides, one path at a time, whether preempt may replace what is there;
it cannot see that an output is also one of the command's inputs (`threshold S.csv
--counts S.csv`), a folder holding one (`preprocess --out rawm` with the experiment
folders in rawm), another output's path (two `report` outputs on one file), or a thing a
file must never replace (a FIFO, a symlink, a device). Paths are compared resolved, so a
symlink or `..` hides nothing; a forced folder may hold only what the command writes.
Every refusal is an `io.OutputError`: one line naming the flag and the path, exit 2.

Example:
  outpaths.check({"--counts": args.counts, "--plot": args.plot}, inputs=[args.scores])
"""

from __future__ import annotations

import os
import stat
import tempfile
from collections.abc import Collection, Iterable, Mapping
from pathlib import Path, PurePosixPath

from preempt import io
from preempt.io import OutputError

#: what a temporary's name adds to its output's (`.NAME.<pid>.<8 hex>.tmp`, pid of 10 digits)
TEMP_EXTRA = len("..0123456789.0123abcd.tmp")

#: help of the commands' --force: io's rule, narrowed by `check`
FORCE_HELP = f"{io.FORCE_HELP}, and only one holding nothing but this command's outputs"

PathArg = str | Path | None

_KINDS = (
    (stat.S_ISLNK, "a symlink"),
    (stat.S_ISDIR, "a folder"),
    (stat.S_ISFIFO, "a FIFO"),
    (stat.S_ISCHR, "a character device"),
    (stat.S_ISBLK, "a block device"),
    (stat.S_ISSOCK, "a socket"),
)


def real(path: str | Path) -> Path:
    """`path` absolute with every symlink and `..` resolved, except a final symlink (which an
    output never replaces, so it is compared as the link itself)."""
    path = Path(path)
    return path.parent.resolve() / path.name if path.is_symlink() else path.resolve()


def _kind(path: Path) -> str | None:
    """What is at `path` if it is not a regular file (None: a regular file, or nothing)."""
    try:
        mode = os.lstat(path).st_mode
    except FileNotFoundError:
        return None
    return next((what for test, what in _KINDS if test(mode)), None)


def _existing_ancestor(path: Path) -> Path:
    while not path.exists() and path != path.parent:
        path = path.parent
    return path


def _limit(folder: Path, name: str, default: int) -> int:
    try:
        return os.pathconf(folder, name)
    except (OSError, ValueError):
        return default


def check_name(flag: str, path: str | Path) -> None:
    """Raise unless `path` names a file or folder (not `/`, `.` or `..`) whose temporary's
    name and path fit the filesystem's limits (checked on the text: a path too long for
    the kernel cannot even be looked at)."""
    given = Path(path)
    if given.name in ("", ".", ".."):
        raise OutputError(
            f"{flag} {str(path)!r}: names no file of its own (the root, `.` or `..`): "
            f"give a name, e.g. {flag} out/NAME"
        )
    absolute = Path(os.path.abspath(given))
    shown = repr(str(path)) if len(str(path)) <= 60 else repr(str(path)[:60]) + "..."
    path_max = _limit(Path(absolute.anchor), "PC_PATH_MAX", 4096) - TEMP_EXTRA
    if len(os.fsencode(str(absolute))) >= path_max:
        raise OutputError(
            f"{flag} {shown}: the path is over the {path_max} bytes this filesystem allows "
            "(with room for the temporary): choose a shorter one"
        )
    name_max = _limit(Path(absolute.anchor), "PC_NAME_MAX", 255)
    *folders, name = (len(os.fsencode(part)) for part in absolute.parts[1:])
    if name > name_max - TEMP_EXTRA or any(n > name_max for n in folders):
        raise OutputError(
            f"{flag} {shown}: a name in it is over the {name_max} bytes this filesystem "
            f"allows ({name_max - TEMP_EXTRA} for the last, with room for the temporary): "
            "choose a shorter name"
        )


def _resolved(label: str, path: Path, *, output: bool) -> Path:
    """`real(path)` of an output, `path.resolve()` of an input, or a one-line refusal."""
    try:
        return real(path) if output else path.resolve()
    except (OSError, RuntimeError) as err:  # a symlink loop, a folder that cannot be searched
        raise OutputError(
            f"{label} {path}: cannot be resolved ({err}): fix the path or choose another"
        ) from err


def _relation(out: Path, source: Path) -> str | None:
    """How output `out` would touch input `source` (both resolved), if it would."""
    if out == source:
        return "is the input"
    if out.is_relative_to(source):
        return "is inside the input folder"
    if source.is_relative_to(out):
        return "holds the input"
    return None


def _foreign(folder: Path, writes: Collection[str]) -> str | None:
    """The first entry of `folder` (relative, sorted walk) that is neither one of `writes`,
    a folder on the way to one, nor the marker; None if there is none."""
    wanted = {PurePosixPath(w) for w in writes}
    ways = {parent for w in wanted for parent in w.parents}
    for top, dirs, files in os.walk(folder):
        dirs.sort()
        here = PurePosixPath(Path(top).relative_to(folder).as_posix())
        for name in sorted(files):
            rel = here / name
            if rel not in wanted and rel != PurePosixPath(io.MARKER):
                return rel.as_posix()
        for name in dirs:
            if here / name not in ways:
                return (here / name).as_posix() + "/"
    return None


def _probe(flag: str, path: Path) -> None:
    """Raise unless a file can be created where `path`'s temporary will be (an unnamed one,
    so that nothing is left even if the process dies here): `os.access` says yes to root
    where the kernel says no (/sys)."""
    try:
        with tempfile.TemporaryFile(dir=_existing_ancestor(real(path).parent)):
            pass
    except OSError as err:
        raise OutputError(
            f"{flag} {path}: cannot be written there ({err.strerror}): choose another path"
        ) from err


def _check_file(flag: str, path: Path) -> None:
    kind = _kind(path)
    if kind is not None:
        raise OutputError(
            f"{flag} {path}: is {kind}; an output replaces only a regular file or nothing: "
            "choose another path"
        )
    io.check_output_file(path)
    _probe(flag, path)


def _check_dir(flag: str, path: Path, *, force: bool, writes: Collection[str]) -> None:
    where = real(path)
    cwd = Path.cwd().resolve()
    if cwd.is_relative_to(where):
        raise OutputError(
            f"{flag} {path}: is the working folder or holds it, which is never replaced: "
            "choose another output folder"
        )
    io.check_output_dir(path, force=force)
    _probe(flag, path)
    if force and where.is_dir() and not io.is_marked(where):
        foreign = _foreign(where, writes)
        if foreign is not None:
            raise OutputError(
                f"{flag} {path}: holds {foreign!r}, which this command does not write; "
                "--force replaces only a folder of its own outputs: move that away or "
                "choose another output folder"
            )


def check(
    files: Mapping[str, PathArg] | None = None,
    dirs: Mapping[str, PathArg] | None = None,
    *,
    inputs: Iterable[PathArg] = (),
    force: bool = False,
    writes: Collection[str] = (),
) -> None:
    """Raise `OutputError` unless every output may be written.

    `files` and `dirs` map a flag (for the message) to an output file or folder (None: not
    asked for). No output may be, be inside, or hold an input or another output; a file
    output replaces only a regular file; a folder output is never the working folder or
    one holding it, and with `force` an unmarked folder is replaced only if it holds
    nothing but `writes` (relative paths of the files the command writes into it).
    """
    outputs = [(flag, Path(p), False) for flag, p in (files or {}).items() if p is not None]
    outputs += [(flag, Path(p), True) for flag, p in (dirs or {}).items() if p is not None]
    sources = [
        (Path(i), _resolved("input", Path(i), output=False)) for i in inputs if i is not None
    ]
    seen: list[tuple[str, Path, Path]] = []
    for flag, path, folder in outputs:
        check_name(flag, path)
        where = _resolved(flag, path, output=True)
        for source, resolved in sources:
            why = _relation(where, resolved)
            if why is not None:
                raise OutputError(
                    f"{flag} {path}: {why} {source}: choose an output path apart from the inputs"
                )
        for other_flag, other, other_where in seen:
            if _relation(where, other_where) is not None:
                raise OutputError(
                    f"{flag} {path}: is, holds or is inside the output {other_flag} {other}; "
                    "each output needs its own path"
                )
        seen.append((flag, path, where))
        if folder:
            _check_dir(flag, path, force=force, writes=writes)
        else:
            _check_file(flag, path)
