"""Stage `fetch`: mirror and download paths, verification, safe extraction, atomicity."""

from __future__ import annotations

import functools
import gzip
import http.server
import io
import shutil
import tarfile
import threading
from collections.abc import Iterator
from dataclasses import replace
from pathlib import Path

import pytest
import requests
from builders import params_file

from preempt import cli
from preempt.data import fetch as fetch_mod
from preempt.data.fetch import FetchError, Source, fetch
from preempt.data.synthetic import SyntheticDataset, manifest_text, write_archive
from preempt.io import MARKER


def n_manifest(ds: SyntheticDataset) -> int:
    return len(ds.manifest.read_text().splitlines())


def installed(out: Path) -> str:
    """The manifest of a fetched folder, less the marker of preempt's outputs (it holds one)."""
    assert (out / MARKER).is_file()
    lines = manifest_text(out).splitlines(keepends=True)
    return "".join(line for line in lines if not line.endswith(f"  {MARKER}\n"))


def test_fetch_from_mirror_installs_verified_files(
    synthetic: SyntheticDataset, source: Source, tmp_path: Path
) -> None:
    out = tmp_path / "data" / "raw"
    assert fetch(source, out, synthetic.mirror) == n_manifest(synthetic)
    assert installed(out) == synthetic.manifest.read_text()
    # nothing but data/raw is left next to it (no temporary folder, no download)
    assert [p.name for p in out.parent.iterdir()] == ["raw"]


def test_refetch_replaces_previous_output(
    synthetic: SyntheticDataset, source: Source, tmp_path: Path
) -> None:
    out = tmp_path / "raw"
    fetch(source, out, synthetic.mirror)
    (out / "stale.txt").write_text("left from before")
    fetch(source, out, synthetic.mirror)
    assert not (out / "stale.txt").exists()


def test_mirror_without_archive(source: Source, tmp_path: Path) -> None:
    with pytest.raises(FetchError, match=r"holds no .*tar\.gz: put the archive there"):
        fetch(source, tmp_path / "raw", tmp_path)
    assert not (tmp_path / "raw").exists()


def test_offline_without_mirror_says_what_to_do(
    source: Source, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    def offline(*args: object, **kwargs: object) -> None:
        raise requests.ConnectionError("Name or service not known")

    monkeypatch.setattr(requests, "get", offline)
    with pytest.raises(FetchError, match="offline: set PREEMPT_DATA_MIRROR"):
        fetch(source, tmp_path / "raw", None)
    assert list(tmp_path.iterdir()) == []  # no download, no temporary folder left


@pytest.fixture
def http_mirror(synthetic: SyntheticDataset) -> Iterator[str]:
    """The synthetic mirror folder served on 127.0.0.1 (a stand-in for GitHub)."""
    handler = functools.partial(
        http.server.SimpleHTTPRequestHandler, directory=str(synthetic.mirror)
    )
    handler.log_message = lambda *a, **k: None  # type: ignore[method-assign]
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        yield f"http://127.0.0.1:{server.server_address[1]}"
    finally:
        server.shutdown()
        server.server_close()
        thread.join()


def test_default_path_downloads_over_http(
    synthetic: SyntheticDataset, source: Source, http_mirror: str, tmp_path: Path
) -> None:
    top = synthetic.tree.name
    upstream = replace(source, archive_url=f"{http_mirror}/{top}.tar.gz")
    out = tmp_path / "raw"
    assert fetch(upstream, out, None) == n_manifest(synthetic)
    assert installed(out) == synthetic.manifest.read_text()
    assert [p.name for p in tmp_path.iterdir()] == ["raw"]


def test_http_error_is_reported(source: Source, http_mirror: str, tmp_path: Path) -> None:
    missing = replace(source, archive_url=f"{http_mirror}/nothing.tar.gz")
    with pytest.raises(FetchError, match="404"):
        fetch(missing, tmp_path / "raw", None)
    assert list(tmp_path.iterdir()) == []


def test_url_is_filled_from_repo_and_commit() -> None:
    template = "{repo_url}/archive/{commit}.tar.gz"
    s = Source("https://github.com/o/r/", "abc", template, Path("m"), timeout_s=1, skip=())
    assert s.url == "https://github.com/o/r/archive/abc.tar.gz"
    assert s.archive_name == "r-abc.tar.gz"


# --- verification and damaged archives -------------------------------------------------


def _mirror_with(tmp_path: Path, synthetic: SyntheticDataset, build) -> Path:
    """A mirror folder whose archive is `build(path)`'s (same name as the good one)."""
    mirror = tmp_path / "mirror"
    mirror.mkdir()
    build(mirror / synthetic.archive.name)
    return mirror


def _assert_no_output(tmp_path: Path) -> None:
    assert not (tmp_path / "raw").exists()
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".raw")]


def test_checksum_mismatch_fails_and_names_the_file(
    synthetic: SyntheticDataset, source: Source, tmp_path: Path
) -> None:
    tree = tmp_path / "tree" / synthetic.tree.name
    tree.parent.mkdir()
    shutil.copytree(synthetic.tree, tree)
    victim = sorted((tree / "Twist-Training").iterdir())[0]
    victim.write_bytes(victim.read_bytes().replace(b",0,-50", b",1,-50", 1))
    mirror = _mirror_with(tmp_path, synthetic, lambda p: write_archive(tree, p))
    with pytest.raises(
        FetchError, match=r"1 file\(s\) fail their SHA-256 checksum: Twist-Training/"
    ):
        fetch(source, tmp_path / "raw", mirror)
    _assert_no_output(tmp_path)


def test_missing_and_unexpected_files(
    synthetic: SyntheticDataset, source: Source, tmp_path: Path
) -> None:
    tree = tmp_path / "tree" / synthetic.tree.name
    shutil.copytree(synthetic.tree, tree)
    sorted((tree / "Twist-Reactive-Verification").iterdir())[0].unlink()
    (tree / "Twist-Training" / "extra.csv").write_text("x\n")
    mirror = _mirror_with(tmp_path, synthetic, lambda p: write_archive(tree, p))
    with pytest.raises(FetchError) as err:
        fetch(source, tmp_path / "raw", mirror)
    assert "1 file(s) of the manifest missing: Twist-Reactive-Verification/" in str(err.value)
    assert "1 unexpected file(s) not in the manifest: Twist-Training/extra.csv" in str(err.value)
    _assert_no_output(tmp_path)


def test_skipped_member_is_left_out(
    synthetic: SyntheticDataset, source: Source, tmp_path: Path
) -> None:
    tree = tmp_path / "tree" / synthetic.tree.name
    shutil.copytree(synthetic.tree, tree)
    (tree / ".gitignore").write_text("*.pyc\n")
    mirror = _mirror_with(tmp_path, synthetic, lambda p: write_archive(tree, p))
    with pytest.raises(FetchError, match="unexpected file"):
        fetch(source, tmp_path / "raw", mirror)
    fetch(replace(source, skip=(".gitignore",)), tmp_path / "raw", mirror)
    assert not (tmp_path / "raw" / ".gitignore").exists()


def test_truncated_archive(synthetic: SyntheticDataset, source: Source, tmp_path: Path) -> None:
    data = synthetic.archive.read_bytes()
    mirror = _mirror_with(tmp_path, synthetic, lambda p: p.write_bytes(data[: len(data) // 2]))
    with pytest.raises(FetchError, match="truncated or corrupt archive"):
        fetch(source, tmp_path / "raw", mirror)
    _assert_no_output(tmp_path)


def test_not_gzip(synthetic: SyntheticDataset, source: Source, tmp_path: Path) -> None:
    mirror = _mirror_with(tmp_path, synthetic, lambda p: p.write_bytes(b"<html>rate limited"))
    with pytest.raises(FetchError, match="truncated or corrupt archive"):
        fetch(source, tmp_path / "raw", mirror)


def test_failure_keeps_the_previous_output(
    synthetic: SyntheticDataset, source: Source, tmp_path: Path
) -> None:
    out = tmp_path / "raw"
    fetch(source, out, synthetic.mirror)
    before = manifest_text(out)
    data = synthetic.archive.read_bytes()
    bad = tmp_path / "bad"
    bad.mkdir()
    (bad / synthetic.archive.name).write_bytes(data[: len(data) - 100])
    with pytest.raises(FetchError):
        fetch(source, out, bad)
    assert manifest_text(out) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad", "raw"]


def test_interrupted_extraction_leaves_nothing(
    synthetic: SyntheticDataset, source: Source, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    calls = {"n": 0}
    real_copy = fetch_mod._copy_hashed

    def interrupted(src, target):  # type: ignore[no-untyped-def]
        calls["n"] += 1
        if calls["n"] == 5:
            raise KeyboardInterrupt
        return real_copy(src, target)

    monkeypatch.setattr(fetch_mod, "_copy_hashed", interrupted)
    with pytest.raises(KeyboardInterrupt):
        fetch(source, tmp_path / "raw", synthetic.mirror)
    assert list(tmp_path.iterdir()) == []


# --- hostile archives --------------------------------------------------------------------


def _hostile(path: Path, top: str, member: tarfile.TarInfo, data: bytes = b"") -> None:
    buf = io.BytesIO()
    with tarfile.open(fileobj=buf, mode="w") as tar:
        folder = tarfile.TarInfo(top)
        folder.type = tarfile.DIRTYPE
        tar.addfile(folder)
        tar.addfile(member, io.BytesIO(data) if member.isfile() else None)
    path.write_bytes(gzip.compress(buf.getvalue()))


def _member(name: str, kind: bytes = tarfile.REGTYPE, linkname: str = "", size: int = 0):
    info = tarfile.TarInfo(name)
    info.type = kind
    info.linkname = linkname
    info.size = size
    return info


@pytest.mark.parametrize(
    ("member", "message"),
    [
        (_member("{top}/../../evil.txt", size=4), "contains '..'"),
        (_member("/tmp/evil.txt", size=4), "absolute path"),
        (_member("{top}/LICENSE", tarfile.SYMTYPE, linkname="/etc/passwd"), "is a link"),
        (_member("{top}/LICENSE", tarfile.LNKTYPE, linkname="/etc/passwd"), "is a link"),
        (_member("{top}/dev", tarfile.CHRTYPE), "device or special file"),
        (_member("{top}/fifo", tarfile.FIFOTYPE), "device or special file"),
        (_member("other-top/LICENSE", size=4), "outside the single top folder"),
    ],
)
def test_unsafe_members_are_refused(
    synthetic: SyntheticDataset,
    source: Source,
    tmp_path: Path,
    member: tarfile.TarInfo,
    message: str,
) -> None:
    top = synthetic.tree.name
    member.name = member.name.replace("{top}", top)
    mirror = _mirror_with(
        tmp_path, synthetic, lambda p: _hostile(p, top, member, b"evil"[: member.size])
    )
    with pytest.raises(FetchError, match=message):
        fetch(source, tmp_path / "raw", mirror)
    _assert_no_output(tmp_path)
    assert not (tmp_path.parent / "evil.txt").exists()


def test_manifest_errors_name_the_line(
    synthetic: SyntheticDataset, tmp_path: Path, source_for
) -> None:
    bad = tmp_path / "SUMS"
    bad.write_text(synthetic.manifest.read_text() + "not a checksum line\n")
    n = len(synthetic.manifest.read_text().splitlines()) + 1
    with pytest.raises(FetchError, match=f"SUMS:{n}: not a `sha256sum` line"):
        fetch(source_for(synthetic.commit, bad), tmp_path / "raw", synthetic.mirror)


def test_fetch_command_uses_the_mirror_variable(
    synthetic: SyntheticDataset, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    source = {
        "repo_url": "https://example.invalid/o/Preemptive-BT_WRS-Bearing-Data",
        "commit": synthetic.commit,
        "archive_url": "{repo_url}/archive/{commit}.tar.gz",
        "manifest": str(synthetic.manifest),
        "timeout_s": 1,
    }
    params = params_file(tmp_path, {"data": {"source": source}})
    args = ["fetch", "--out", str(tmp_path / "raw"), "--params", str(params)]
    monkeypatch.setenv("PREEMPT_DATA_MIRROR", str(synthetic.mirror))
    assert cli.main(args) == 0
    assert installed(tmp_path / "raw") == synthetic.manifest.read_text()
    monkeypatch.setenv("PREEMPT_DATA_MIRROR", str(tmp_path / "nowhere"))
    assert cli.main(args) == 1
