"""Stage `fetch`: the dataset archive of the pinned commit -> verified files in data/raw.

Upstream (GitHub's source archive of `data.source.commit`) is the default; when the
environment variable PREEMPT_DATA_MIRROR names a folder, the archive is taken from there
instead (`<repo>-<commit>.tar.gz`). The variable is not a DVC dependency, and need not be:
whichever source is used, every extracted file must match the SHA-256 manifest committed
in the project (`data.source.manifest`), so the output is byte-identical or the stage fails.

Extraction is defensive: only regular files and folders, no absolute paths, no `..`, no
links or devices, one top folder (stripped). Everything, the download too, is written
into a temporary sibling of the output and moved into place only after every file checked
out, so an interrupted or failed fetch leaves the previous data/raw, or none, never part
of one; and a killed one leaves a temporary that the next write of the output removes.
"""

from __future__ import annotations

import gzip
import hashlib
import logging
import os
import re
import tarfile
import tempfile
import zlib
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path, PurePosixPath
from typing import IO, Any

import requests
from tqdm import tqdm

from preempt import io

log = logging.getLogger(__name__)

MIRROR_ENV = "PREEMPT_DATA_MIRROR"
_CHUNK = 1 << 20
_MANIFEST_LINE = re.compile(r"^([0-9a-f]{64}) [ *](.+)$")


class FetchError(RuntimeError):
    """The dataset could not be fetched or verified; the message says how to fix it."""


@dataclass(frozen=True)
class Source:
    """Where the dataset comes from (params `data.source`)."""

    repo_url: str
    commit: str
    archive_url: str
    manifest: Path
    timeout_s: float
    #: archive members outside the manifest that are not data and are left out
    skip: tuple[str, ...]

    @classmethod
    def from_params(cls, source: dict[str, Any]) -> Source:
        return cls(
            repo_url=str(source["repo_url"]),
            commit=str(source["commit"]),
            archive_url=str(source["archive_url"]),
            manifest=Path(source["manifest"]),
            timeout_s=float(source["timeout_s"]),
            skip=tuple(source["skip"]),
        )

    @property
    def top_folder(self) -> str:
        """GitHub's name for the archive's top folder: `<repo>-<commit>`."""
        return f"{self.repo_url.rstrip('/').rsplit('/', 1)[-1]}-{self.commit}"

    @property
    def archive_name(self) -> str:
        return f"{self.top_folder}.tar.gz"

    @property
    def url(self) -> str:
        # plain replacement, not str.format: no attribute lookups driven by config text
        return self.archive_url.replace("{repo_url}", self.repo_url.rstrip("/")).replace(
            "{commit}", self.commit
        )


def read_manifest(path: Path) -> dict[str, str]:
    """`sha256sum` output -> {relative path: hex digest}."""
    try:
        text = path.read_text()
    except OSError as err:
        raise FetchError(
            f"{path}: checksum manifest not readable ({err}); it is committed with the "
            "project: restore it from git"
        ) from err
    manifest: dict[str, str] = {}
    for number, line in enumerate(text.splitlines(), start=1):
        if not line.strip():
            continue
        match = _MANIFEST_LINE.match(line)
        if match is None:
            raise FetchError(f"{path}:{number}: not a `sha256sum` line: {line!r}")
        manifest[match.group(2)] = match.group(1)
    if not manifest:
        raise FetchError(f"{path}: checksum manifest is empty")
    return manifest


def download(url: str, dest: Path, timeout_s: float) -> None:
    """Stream `url` into `dest` with a progress bar (requests, with a timeout)."""
    hint = (
        f"this machine may be offline: set {MIRROR_ENV} to a folder holding the archive "
        "(e.g. ../shared/datasets), or retry when the network is back"
    )
    try:
        with requests.get(url, stream=True, timeout=timeout_s) as response:
            response.raise_for_status()
            total = int(response.headers.get("Content-Length") or 0) or None
            written = 0
            with (
                dest.open("wb") as out,
                tqdm(total=total, unit="B", unit_scale=True, desc="download") as bar,
            ):
                for chunk in response.iter_content(chunk_size=_CHUNK):
                    out.write(chunk)
                    written += len(chunk)
                    bar.update(len(chunk))
    except requests.HTTPError as err:
        raise FetchError(f"download of {url} failed: {err}; check data.source in conf/") from err
    except requests.RequestException as err:
        raise FetchError(f"cannot download {url}: {err}; {hint}") from err
    if total is not None and written != total:
        raise FetchError(
            f"download of {url} truncated: {written} of {total} bytes; retry the fetch"
        )


def _member_path(member: tarfile.TarInfo, archive: Path) -> PurePosixPath:
    """The member's path inside the top folder, refusing anything unsafe."""
    name = member.name
    path = PurePosixPath(name)
    if not path.parts:
        raise FetchError(f"{archive}: member with an empty name; refusing to extract")
    if name.startswith("/") or path.is_absolute() or "\\" in name or ":" in path.parts[0]:
        raise FetchError(f"{archive}: member {name!r} has an absolute path; refusing to extract")
    if ".." in path.parts:
        raise FetchError(f"{archive}: member {name!r} contains '..'; refusing to extract")
    if not (member.isfile() or member.isdir()):
        kind = "link" if (member.issym() or member.islnk()) else "device or special file"
        raise FetchError(f"{archive}: member {name!r} is a {kind}; refusing to extract")
    return path


def extract_verified(
    archive: Path, dest: Path, manifest: dict[str, str], skip: tuple[str, ...]
) -> int:
    """Extract `archive` (top folder stripped) into `dest`, checking every file's SHA-256.

    Returns the number of files written. Raises FetchError naming every unexpected,
    missing or mismatching file, or the archive's fault if it is truncated or corrupt.
    """
    top: str | None = None
    seen: set[str] = set()
    unexpected: list[str] = []
    mismatched: list[str] = []
    try:
        with (
            tarfile.open(archive, "r:gz") as tar,
            tqdm(total=len(manifest), unit="file", desc="extract") as bar,
        ):
            for member in tar:
                path = _member_path(member, archive)
                if top is None:
                    top = path.parts[0]
                if path.parts[0] != top:
                    raise FetchError(
                        f"{archive}: member {member.name!r} is outside the single top folder "
                        f"{top!r}; not a source archive of the dataset"
                    )
                if len(path.parts) == 1:
                    if member.isdir():
                        continue
                    raise FetchError(
                        f"{archive}: member {member.name!r} is not inside a top folder; "
                        "not a source archive of the dataset"
                    )
                rel = PurePosixPath(*path.parts[1:]).as_posix()
                if member.isdir():
                    continue
                if rel in skip:
                    log.info("leaving out %s (not data, listed in data.source.skip)", rel)
                    continue
                if rel not in manifest:
                    unexpected.append(rel)
                    continue
                target = dest.joinpath(*PurePosixPath(rel).parts)
                target.parent.mkdir(parents=True, exist_ok=True)
                source = tar.extractfile(member)
                if source is None:  # cannot happen for a regular file; be explicit anyway
                    raise FetchError(f"{archive}: cannot read member {member.name!r}")
                if _copy_hashed(source, target) != manifest[rel]:
                    mismatched.append(rel)
                seen.add(rel)
                bar.update(1)
    except (tarfile.TarError, EOFError, zlib.error, gzip.BadGzipFile) as err:
        raise FetchError(
            f"{archive}: truncated or corrupt archive ({type(err).__name__}: {err}); "
            "delete it and fetch again (or replace the mirror's copy)"
        ) from err
    missing = sorted(set(manifest) - seen)
    faults = []
    if mismatched:
        faults.append(f"{len(mismatched)} file(s) fail their SHA-256 checksum: {_few(mismatched)}")
    if missing:
        faults.append(f"{len(missing)} file(s) of the manifest missing: {_few(missing)}")
    if unexpected:
        faults.append(
            f"{len(unexpected)} unexpected file(s) not in the manifest: {_few(unexpected)}"
        )
    if faults:
        raise FetchError(
            f"{archive} does not match the checksum manifest: " + "; ".join(faults) + ". "
            "The archive is not the pinned commit's (or is damaged): check data.source "
            f"and the {MIRROR_ENV} mirror, then fetch again"
        )
    return len(seen)


def _few(names: list[str], n: int = 5) -> str:
    shown = ", ".join(names[:n])
    return shown + (f" (+{len(names) - n} more)" if len(names) > n else "")


def _copy_hashed(source: IO[bytes], target: Path) -> str:
    digest = hashlib.sha256()
    with target.open("wb") as out:
        while chunk := source.read(_CHUNK):
            digest.update(chunk)
            out.write(chunk)
    return digest.hexdigest()


@contextmanager
def _archive(source: Source, work_dir: Path, mirror: Path | None) -> Iterator[Path]:
    """The archive file: the mirror's copy, or a download into `work_dir` removed afterwards."""
    if mirror is not None:
        path = mirror / source.archive_name
        if not path.is_file():
            raise FetchError(
                f"{MIRROR_ENV}={mirror} holds no {source.archive_name}: put the archive there, "
                f"or unset {MIRROR_ENV} to download it from {source.url}"
            )
        log.info("using the mirror's archive %s", path)
        yield path
        return
    fd, tmp = tempfile.mkstemp(prefix=".download-", suffix=".tar.gz.tmp", dir=work_dir)
    os.close(fd)
    try:
        log.info("downloading %s", source.url)
        download(source.url, Path(tmp), source.timeout_s)
        yield Path(tmp)
    finally:
        Path(tmp).unlink(missing_ok=True)


def mirror_from_env() -> Path | None:
    value = os.environ.get(MIRROR_ENV, "").strip()
    return Path(value) if value else None


def fetch(source: Source, out: str | Path, mirror: Path | None = None) -> int:
    """Fetch, verify and atomically install the dataset at `out`; the number of files."""
    out = Path(out)
    manifest = read_manifest(source.manifest)
    with io.atomic_dir(out) as tmp, _archive(source, tmp, mirror) as archive:
        n = extract_verified(archive, tmp, manifest, source.skip)
    log.info("fetched %d files into %s, all matching %s", n, out, source.manifest)
    return n
