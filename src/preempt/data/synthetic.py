"""A small synthetic dataset in exactly the real layout and format, for tests and notebooks.

`make_dataset(dest)` writes what GitHub's source archive of the real dataset holds (one top
folder `<repo>-<commit>/` with LICENSE, README.md and the three experiment folders of
one-attempt CSVs), its `sha256sum` manifest and the `.tar.gz` archive named like the real
one, so `fetch` can run against it as a mirror. The traces imitate the real ones where
the pipeline depends on them: 50 Hz with jitter, held sensor values, a noisy Fz baseline
near 0 N and a downward Fz step at contact, CRLF line endings, rows without fractional
seconds, both detector formats, and the live detector output starting a fixed number of
samples after contact in preemptive files. It is not a model of the task's physics.
"""

from __future__ import annotations

import hashlib
import io
import tarfile
from dataclasses import dataclass, field
from datetime import datetime, timedelta, timezone
from pathlib import Path

import numpy as np

REPO = "Preemptive-BT_WRS-Bearing-Data"
FAKE_COMMIT = "0" * 40
FOLDERS = {
    "training": "Twist-Training",
    "reactive": "Twist-Reactive-Verification",
    "preemptive": "Twist-Preemptive-Verification",
}
#: success (1) / failure (0) sequence of each experiment, in time order. The verification
#: experiments form episodes F..F S; the reactive one ends with a trailing failure.
DEFAULT_LABELS = {
    "training": (0, 1, 1, 0),
    "reactive": (0, 1, 1, 0, 0, 1, 0),
    "preemptive": (0, 0, 1, 1, 0, 1),
}
#: samples from contact to the first live detector output (the real data show 457)
DETECTOR_LAG = 457
TZ = timezone(timedelta(hours=-7))
#: the recorder's step (50 Hz, as the real data: conf/data `sample_period_s`) and its
#: jitter, in microseconds; the generator imitates a recording, it reads no params
_PERIOD_US = 20_000
_JITTER_US = 5_000


@dataclass
class SyntheticDataset:
    """Where the generator wrote, and the ground truth it used."""

    tree: Path  # the top folder <repo>-<commit>/ (what data/raw becomes)
    mirror: Path  # folder holding the archive and manifest
    archive: Path
    manifest: Path
    commit: str
    #: per experiment key, per attempt in time order: (relative path, label, contact index, n)
    attempts: dict[str, list[tuple[str, int, int, int]]] = field(default_factory=dict)


def _trace(rng: np.random.Generator, n: int, contact: int, success: bool) -> np.ndarray:
    """(n, 6) F/T values: held sensor samples, noise, drift and a downward Fz step at contact."""
    idx = np.repeat(np.arange(n), rng.integers(1, 4, size=n))[:n]  # each value held 1-3 rows
    scale = np.array([1.0, 1.0, 1.0, 0.05, 0.05, 0.05])
    ft = rng.normal(0.0, 0.4, size=(n, 6))[idx] * scale
    ft[:, 2] += np.linspace(0.0, rng.uniform(-1.0, 1.0), n)  # slow drift
    after = np.arange(n) >= contact
    level = -6.0 if success else -15.0
    ft[after, 2] += level + rng.normal(0.0, 1.0, size=int(after.sum()))
    ft[after, 5] += 0.1 * np.sin(np.arange(int(after.sum())) / 25.0)
    return ft


def _format_rows(stamps: list[datetime], ft: np.ndarray, label: int, detector: list[str]) -> bytes:
    lines = []
    for stamp, row, det in zip(stamps, ft, detector, strict=True):
        values = ",".join(repr(float(v)) for v in row)
        lines.append(f"{stamp.isoformat(sep=' ')},{values},{label},{det}\r\n")
    return "".join(lines).encode()


def _attempt_file(
    rng: np.random.Generator, start: datetime, label: int, fmt: str
) -> tuple[bytes, int, int, float]:
    """One attempt's CSV bytes, its contact index, sample count and duration (s)."""
    contact = int(rng.integers(300, 420))
    n = contact + int(rng.integers(470, 520) if label else rng.integers(700, 900))
    ft = _trace(rng, n, contact, bool(label))
    steps = rng.integers(_PERIOD_US - _JITTER_US, _PERIOD_US + _JITTER_US, size=n)
    offsets_us = np.cumsum(steps) - _PERIOD_US
    stamps = [start + timedelta(microseconds=int(u)) for u in offsets_us]
    for k in rng.choice(n, size=3, replace=False):  # some rows without fractional seconds
        stamps[k] = stamps[k].replace(microsecond=0)
    stamps.sort()
    for k in range(1, n):  # keep timestamps strictly increasing after rounding
        if stamps[k] <= stamps[k - 1]:
            stamps[k] = stamps[k - 1] + timedelta(microseconds=1)
    if fmt == "reactive":
        detector = ["-50"] * n
    else:
        detector = ['"(-50.0, -50.0)"'] * n
        if fmt == "preemptive":
            for k in range(contact + DETECTOR_LAG, n):
                p_s = (0.95 if label else 0.05) + rng.uniform(-0.04, 0.04)
                detector[k] = f'"[{p_s!r}, {1.0 - p_s!r}]"'
    duration = (stamps[-1] - stamps[0]).total_seconds()
    return _format_rows(stamps, ft, label, detector), contact, n, duration


def make_dataset(
    dest: str | Path,
    labels: dict[str, tuple[int, ...]] | None = None,
    seed: int = 0,
    commit: str = FAKE_COMMIT,
) -> SyntheticDataset:
    """Write the synthetic tree, manifest and archive under `dest`; return where."""
    dest = Path(dest)
    labels = labels or DEFAULT_LABELS
    rng = np.random.default_rng(seed)
    top = f"{REPO}-{commit}"
    tree = dest / "tree" / top
    tree.mkdir(parents=True)
    (tree / "LICENSE").write_text("MIT License (synthetic test data)\n")
    (tree / "README.md").write_text("# Synthetic bearing-insertion data for tests\n")
    start = datetime(2022, 9, 9, 10, 0, 0, 123456, tzinfo=TZ)
    ds = SyntheticDataset(
        tree=tree,
        mirror=dest / "mirror",
        archive=dest / "mirror" / f"{top}.tar.gz",
        manifest=dest / "mirror" / f"{top}.SHA256SUMS",
        commit=commit,
    )
    for key, folder in FOLDERS.items():
        (tree / folder).mkdir()
        ds.attempts[key] = []
        for k, label in enumerate(labels.get(key, ())):
            if key == "training":
                fmt = "reactive"
            elif key == "reactive":
                fmt = "reactive" if k % 2 == 0 else "pending"
            else:
                fmt = "preemptive"
            data, contact, n, duration = _attempt_file(rng, start, label, fmt)
            # like the real names: local wall time, one hour ahead of the -07:00 stamps
            name = f"Lrg-Bearing_Twist-Insert_{(start + timedelta(hours=1)):%Y-%m-%d_%H-%M-%S}.csv"
            (tree / folder / name).write_bytes(data)
            ds.attempts[key].append((f"{folder}/{name}", label, contact, n))
            start += timedelta(seconds=duration + float(rng.uniform(3.0, 9.0)))
        start += timedelta(hours=2)
    ds.mirror.mkdir(parents=True)
    ds.manifest.write_text(manifest_text(tree))
    write_archive(tree, ds.archive)
    return ds


def manifest_text(tree: Path) -> str:
    """`sha256sum`-format lines for every file under `tree`, paths relative to it, sorted."""
    lines = []
    for path in sorted(p for p in tree.rglob("*") if p.is_file()):
        digest = hashlib.sha256(path.read_bytes()).hexdigest()
        lines.append(f"{digest}  {path.relative_to(tree).as_posix()}\n")
    return "".join(lines)


def write_archive(tree: Path, archive: Path, extra: list[tarfile.TarInfo] | None = None) -> None:
    """A GitHub-style source archive: every file under the single top folder `tree.name`."""
    archive.parent.mkdir(parents=True, exist_ok=True)
    with tarfile.open(archive, "w:gz") as tar:
        tar.add(tree, arcname=tree.name)
        for info in extra or []:
            tar.addfile(info, io.BytesIO(b"x" * info.size) if info.isfile() else None)
