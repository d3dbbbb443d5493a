"""The team's DVC remote, for real and offline: push, then pull into a fresh clone.

The S3 case uses the project's committed `.dvc/config` (default remote `storage`) against a
local S3-compatible server (moto's server mode): the bucket is set with `dvc remote modify
--local` as `make remote` does, the endpoint and credentials come from the standard AWS
variables only. The local-directory case is the no-server alternative of docs/remote.md.
Each checks `dvc status -c` and that the pulled outputs have the hashes in `dvc.lock`.
"""

from __future__ import annotations

import hashlib
import logging
import shutil
import subprocess
from collections.abc import Iterator
from pathlib import Path

import pytest
import yaml
from pipeline_copy import run_dvc

from preempt.paths import PROJECT_ROOT

pytestmark = pytest.mark.slow  # integration: a local S3 server (moto) and dvc push/pull in a copy

boto3 = pytest.importorskip("boto3")
moto_server = pytest.importorskip("moto.server")

BUCKET = "team-bucket"
STAGE = """\
stages:
  make:
    cmd: mkdir -p out && echo attempt > out/a.txt && head -c 4096 /dev/urandom > out/b.bin
      && echo weights > model.txt
    outs:
      - out
      - model.txt
"""
GIT = ["git", "-c", "user.name=test", "-c", "user.email=test@example.invalid"]


def _dvc(repo: Path, env: dict[str, str], *args: str) -> str:
    done = run_dvc(repo, *args, env=env, timeout=120)
    assert done.returncode == 0, f"dvc {' '.join(args)}:\n{done.stdout}{done.stderr}"
    return done.stdout


@pytest.fixture
def env(tmp_path: Path) -> dict[str, str]:
    """DVC and AWS settings of this test only: no user config, no real credentials."""
    return {
        "DVC_GLOBAL_CONFIG_DIR": str(tmp_path / "dvc-global"),
        "DVC_SYSTEM_CONFIG_DIR": str(tmp_path / "dvc-system"),
        "DVC_SITE_CACHE_DIR": str(tmp_path / "dvc-site"),
        "AWS_CONFIG_FILE": str(tmp_path / "aws-config"),
        "AWS_SHARED_CREDENTIALS_FILE": str(tmp_path / "aws-credentials"),
        "AWS_ACCESS_KEY_ID": "testing",
        "AWS_SECRET_ACCESS_KEY": "testing",
        "AWS_DEFAULT_REGION": "us-east-1",
    }


@pytest.fixture(scope="module")
def s3_endpoint() -> Iterator[str]:
    """A local S3-compatible server with one empty bucket; its URL."""
    logging.getLogger("werkzeug").setLevel(logging.WARNING)
    server = moto_server.ThreadedMotoServer(ip_address="127.0.0.1", port=0, verbose=False)
    server.start()
    host, port = server.get_host_and_port()
    url = f"http://{host}:{port}"
    boto3.client(
        "s3",
        endpoint_url=url,
        aws_access_key_id="testing",
        aws_secret_access_key="testing",
        region_name="us-east-1",
    ).create_bucket(Bucket=BUCKET)
    yield url
    server.stop()


@pytest.fixture
def project(tmp_path: Path, env: dict[str, str]) -> Path:
    """A one-stage DVC project with the committed .dvc/config, reproduced and committed."""
    repo = tmp_path / "origin"
    repo.mkdir()
    subprocess.run([*GIT, "init", "-q"], cwd=repo, check=True)
    _dvc(repo, env, "init", "-q")
    shutil.copy(PROJECT_ROOT / ".dvc" / "config", repo / ".dvc" / "config")
    (repo / "dvc.yaml").write_text(STAGE)
    _dvc(repo, env, "repro", "-q")
    subprocess.run([*GIT, "add", "-A"], cwd=repo, check=True)
    subprocess.run([*GIT, "commit", "-qm", "outputs"], cwd=repo, check=True)
    return repo


def _md5(path: Path) -> str:
    return hashlib.md5(path.read_bytes()).hexdigest()  # DVC's file hash


def _round_trip(project: Path, clone: Path, env: dict[str, str], *setup: list[str]) -> None:
    """Configure, push, clone, configure the clone the same way, pull; check what arrived."""
    for args in setup:
        _dvc(project, env, *args)
    assert "pushed" in _dvc(project, env, "push")
    subprocess.run(["git", "clone", "-q", str(project), str(clone)], check=True)
    assert not (clone / "out").exists() and not (clone / "model.txt").exists()
    for args in setup:
        _dvc(clone, env, *args)
    _dvc(clone, env, "pull")
    assert "in sync" in _dvc(clone, env, "status", "-c")
    assert "up to date" in _dvc(clone, env, "status")
    for rel in ("out/a.txt", "out/b.bin", "model.txt"):
        assert (clone / rel).read_bytes() == (project / rel).read_bytes(), rel
    outs = {
        o["path"]: o
        for o in yaml.safe_load((clone / "dvc.lock").read_text())["stages"]["make"]["outs"]
    }
    assert outs["model.txt"]["md5"] == _md5(clone / "model.txt")
    listing = {f.relative_to(clone / "out").as_posix(): _md5(f) for f in (clone / "out").iterdir()}
    assert listing == {"a.txt": _md5(project / "out/a.txt"), "b.bin": _md5(project / "out/b.bin")}


def test_committed_remote_is_s3_the_default_and_holds_no_secret() -> None:
    listed = subprocess.run(
        [str(PROJECT_ROOT / ".venv/bin/dvc"), "config", "--list", "--project"],
        cwd=PROJECT_ROOT,
        capture_output=True,
        text=True,
        check=True,
    ).stdout.splitlines()
    settings = dict(line.split("=", 1) for line in listed)
    assert settings["core.remote"] == "storage"
    assert settings["remote.storage.url"].startswith("s3://")
    remote = {k for k in settings if k.startswith("remote.")}
    assert remote == {"remote.storage.url"}  # endpoint, bucket, keys: per clone or env


def test_s3_remote_push_then_pull_into_a_fresh_clone(
    project: Path, tmp_path: Path, env: dict[str, str], s3_endpoint: str
) -> None:
    env["AWS_ENDPOINT_URL_S3"] = s3_endpoint  # the endpoint from the environment only
    url = f"s3://{BUCKET}/preempt"
    _round_trip(
        project, tmp_path / "clone", env, ["remote", "modify", "--local", "storage", "url", url]
    )
    keys = boto3.client(
        "s3",
        endpoint_url=s3_endpoint,
        aws_access_key_id="testing",
        aws_secret_access_key="testing",
        region_name="us-east-1",
    ).list_objects_v2(Bucket=BUCKET, Prefix="preempt/")["Contents"]
    assert len(keys) == 4  # two files of out/, its .dir listing, model.txt


def test_local_directory_remote(project: Path, tmp_path: Path, env: dict[str, str]) -> None:
    shared = tmp_path / "shared-store"
    add = ["remote", "add", "--local", "--default", "shared", str(shared)]
    _round_trip(project, tmp_path / "clone", env, add)
    assert len([p for p in shared.rglob("*") if p.is_file()]) == 4
