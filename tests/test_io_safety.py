"""Outputs replace only what preempt wrote (issue 12, point 2).

`preempt.io`: the marker, refusals (a file is never replaced; a folder of someone else's
files only with --force), stale temporaries of dead writers (and only those) removed, an
interrupted write leaving the old output. Then every command with an output folder: a
user's folder given as its output survives (exit 2, one line, before any work), a file
given as its output is untouched, --force replaces a folder but never a file.
"""

from __future__ import annotations

import json
import logging
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from preempt import config, io
from preempt.cli import main
from preempt.data.synthetic import SyntheticDataset, make_dataset
from preempt.io import MARKER, OutputError, OutputExistsError
from preempt.paths import PROJECT_ROOT

PARAMS = PROJECT_ROOT / "params.yaml"


@pytest.fixture
def user_dir(tmp_path: Path) -> Path:
    """Somebody's folder of files (say ~/thesis), not written by preempt."""
    folder = tmp_path / "thesis"
    (folder / "chapters").mkdir(parents=True)
    (folder / "notes.txt").write_text("years of work\n")
    (folder / "chapters" / "one.tex").write_text("\\chapter{One}\n")
    return folder


def _files(folder: Path) -> dict[str, bytes]:
    return {
        p.relative_to(folder).as_posix(): p.read_bytes() for p in folder.rglob("*") if p.is_file()
    }


def _siblings(path: Path) -> list[str]:
    return sorted(p.name for p in path.parent.iterdir() if p.name != path.name)


def _dead_pid() -> int:
    """The pid of a process that has exited (reaped)."""
    child = subprocess.Popen([sys.executable, "-c", "pass"])
    child.wait()
    return child.pid


def _write(path: Path, text: str = "new", **kwargs: bool) -> None:
    with io.atomic_dir(path, **kwargs) as tmp:
        (tmp / "out.txt").write_text(text)


# --- preempt.io ------------------------------------------------------------------------


def test_a_new_output_folder_is_marked_and_leaves_no_temporaries(tmp_path: Path) -> None:
    out = tmp_path / "out"
    _write(out)
    assert json.loads((out / MARKER).read_text()) == {"tool": "preempt", "version": 1}
    assert (out / "out.txt").read_text() == "new"
    assert io.is_marked(out) and _siblings(out) == []


def test_a_marked_or_empty_folder_is_replaced(tmp_path: Path) -> None:
    out = tmp_path / "out"
    _write(out, "first")
    (out / "stale.txt").write_text("from the first run")
    _write(out, "second")
    assert sorted(_files(out)) == [MARKER, "out.txt"] and (out / "out.txt").read_text() == "second"
    empty = tmp_path / "empty"
    empty.mkdir()
    _write(empty)
    assert io.is_marked(empty) and _siblings(out) == ["empty"]


def test_a_folder_preempt_did_not_write_is_refused_before_the_work(
    user_dir: Path,
) -> None:
    before = _files(user_dir)
    ran = []
    with pytest.raises(OutputExistsError, match="--force") as err, io.atomic_dir(user_dir):
        ran.append(True)
    assert str(user_dir) in str(err.value) and "\n" not in str(err.value)
    assert not ran and _files(user_dir) == before and _siblings(user_dir) == []


def test_a_broken_or_foreign_marker_does_not_count(user_dir: Path) -> None:
    for content in ("not json", '["preempt"]', '{"tool": "other"}'):
        (user_dir / MARKER).write_text(content)
        assert not io.is_marked(user_dir)
        with pytest.raises(OutputExistsError):
            _write(user_dir)


def test_force_replaces_a_folder(user_dir: Path) -> None:
    _write(user_dir, force=True)
    assert sorted(_files(user_dir)) == [MARKER, "out.txt"] and _siblings(user_dir) == []


@pytest.mark.parametrize("force", [False, True])
def test_a_file_or_symlink_is_never_replaced(tmp_path: Path, force: bool) -> None:
    target = tmp_path / "thesis.pdf"
    target.write_bytes(b"%PDF precious")
    link = tmp_path / "link"
    link.symlink_to(tmp_path / "elsewhere", target_is_directory=True)
    (tmp_path / "elsewhere").mkdir()
    for path in (target, link):
        with pytest.raises(OutputExistsError, match="never replaces it") as err:
            _write(path, force=force)
        assert "\n" not in str(err.value)
    assert target.read_bytes() == b"%PDF precious" and link.is_symlink()
    assert list((tmp_path / "elsewhere").iterdir()) == []
    assert sorted(p.name for p in tmp_path.iterdir()) == ["elsewhere", "link", "thesis.pdf"]


def test_an_output_under_a_file_is_refused(tmp_path: Path) -> None:
    (tmp_path / "file").write_text("x")
    with pytest.raises(OutputError, match="is a file"):
        _write(tmp_path / "file" / "out")
    with pytest.raises(OutputError, match="is a file"):
        io.write_text(tmp_path / "file" / "deeper" / "a.json", "{}")
    with pytest.raises(OutputExistsError, match="is a folder, not a file"):
        io.write_text(tmp_path, "{}")


def test_an_output_in_a_read_only_folder_is_refused(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    locked = tmp_path / "locked"
    locked.mkdir()
    real = os.access
    monkeypatch.setattr(os, "access", lambda p, mode: Path(p) != locked and real(p, mode))
    with pytest.raises(OutputError, match="locked is not writable"):
        io.check_output_dir(locked / "deeper" / "out")
    assert list(locked.iterdir()) == []


def test_an_interrupted_write_leaves_the_old_output(tmp_path: Path) -> None:
    out = tmp_path / "out"
    _write(out, "old")
    with pytest.raises(KeyboardInterrupt), io.atomic_dir(out) as tmp:
        (tmp / "out.txt").write_text("half")
        raise KeyboardInterrupt
    assert (out / "out.txt").read_text() == "old" and _siblings(out) == []


def test_a_killed_writer_leaves_the_old_output_and_its_temporary_is_cleaned(
    tmp_path: Path,
) -> None:
    """SIGKILL mid-write (no `finally` runs): the old output stays; the next write removes
    the dead writer's temporary."""
    out = tmp_path / "out"
    _write(out, "old")
    code = (
        "import os, signal, sys\nfrom preempt import io\n"
        "with io.atomic_dir(sys.argv[1]) as tmp:\n"
        "    (tmp / 'out.txt').write_text('half')\n"
        "    os.kill(os.getpid(), signal.SIGKILL)\n"
    )
    done = subprocess.run([sys.executable, "-c", code, str(out)], check=False)
    assert done.returncode == -signal.SIGKILL
    (left,) = _siblings(out)
    assert left.startswith(".out.") and left.endswith(".tmp")
    assert (out / "out.txt").read_text() == "old"
    _write(out, "next")
    assert (out / "out.txt").read_text() == "next" and _siblings(out) == []


def test_only_dead_writers_temporaries_are_removed(tmp_path: Path) -> None:
    out = tmp_path / "out"
    dead, live = _dead_pid(), os.getpid()
    names = {
        "dead_dir": f".out.{dead}.0123abcd.tmp",
        "dead_file": f".out.{dead}.89abcdef.tmp",
        "live": f".out.{live}.0123abcd.tmp",
        "old_style": ".out.k2j4_x9q.tmp",  # before pids were in the name: not provably ours
        "other_target": f".outer.{dead}.0123abcd.tmp",
        "not_hex": f".out.{dead}.NOTHEX12.tmp",
        "user": "out.bak",
    }
    for key, name in names.items():
        if key == "dead_file":
            (tmp_path / name).write_text("partial")
        else:
            (tmp_path / name).mkdir()
            (tmp_path / name / "x").write_text("x")
    _write(out)
    kept = {k for k, name in names.items() if (tmp_path / name).exists()}
    assert kept == set(names) - {"dead_dir", "dead_file"}


def test_a_swap_cut_short_is_undone_and_a_foreign_old_folder_is_kept(tmp_path: Path) -> None:
    """`.NAME.<pid>.<hex>.old` is the previous output between the two renames of a swap."""
    out, dead = tmp_path / "out", _dead_pid()
    _write(out, "previous")
    old = tmp_path / f".out.{dead}.0123abcd.old"
    out.rename(old)  # killed between the renames: only the .old is left
    _write(out, "next")  # ... restored first, then replaced as preempt's own output
    assert (out / "out.txt").read_text() == "next" and _siblings(out) == []

    forced = tmp_path / f".out.{dead}.89abcdef.old"  # a --force'd user folder, cut short
    forced.mkdir()
    (forced / "notes.txt").write_text("mine")
    _write(out, "again")
    assert (forced / "notes.txt").read_text() == "mine"


def test_atomic_path_cleans_only_dead_writers_temporary_files(tmp_path: Path) -> None:
    target = tmp_path / "a.json"
    dead = tmp_path / f".a.json.{_dead_pid()}.0123abcd.tmp"
    live = tmp_path / f".a.json.{os.getpid()}.0123abcd.tmp"
    for path in (dead, live):
        path.write_text("partial")
    io.write_json(target, {"a": 1})
    assert json.loads(target.read_text()) == {"a": 1}
    assert not dead.exists() and live.exists()


def test_a_datasets_files_do_not_rescan_the_folder_per_file(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Inside an unfinished atomic_dir temporary (ours, alive) there is nothing stale: the
    thousands of CSVs of a simulated dataset are written without a listing each."""
    scans = []
    real = io._remove_stale
    monkeypatch.setattr(io, "_remove_stale", lambda path: scans.append(path) or real(path))
    with io.atomic_dir(tmp_path / "raw") as tmp:
        for i in range(50):
            io.write_text(tmp / "Twist-Training" / f"{i}.csv", "x")
    io.write_text(tmp_path / "raw.json", "{}")
    assert scans == [tmp_path / "raw", tmp_path / "raw.json"]


def test_output_dirs_checks_now_and_lends_force_to_the_block(user_dir: Path) -> None:
    with pytest.raises(OutputExistsError), io.output_dirs(user_dir):
        pytest.fail("the block must not run")
    with io.output_dirs(user_dir, None, force=True):
        _write(user_dir)  # a library writer deep inside the command, without a force flag
    assert io.is_marked(user_dir)
    (user_dir / MARKER).unlink()
    with pytest.raises(OutputExistsError):  # the permission ended with the block
        _write(user_dir)


def test_reset_dir_empties_only_what_it_may_replace(tmp_path: Path, user_dir: Path) -> None:
    runs = io.reset_dir(tmp_path / "runs")
    (runs / "job" / "x").parent.mkdir()
    (runs / "job" / "x").write_text("x")
    io.reset_dir(runs)
    assert sorted(_files(runs)) == [MARKER]
    with pytest.raises(OutputExistsError):
        io.reset_dir(user_dir)
    assert (user_dir / "notes.txt").exists()
    io.reset_dir(user_dir, force=True)
    assert sorted(_files(user_dir)) == [MARKER]


def test_the_marker_changes_no_dvc_hash(tmp_path: Path) -> None:
    """.dvcignore lists the marker: a folder hashes the same with it as without it, so the
    outputs' hashes in dvc.lock do not change."""
    import shutil

    from dvc.repo import Repo

    Repo.init(str(tmp_path), no_scm=True)
    shutil.copy(PROJECT_ROOT / ".dvcignore", tmp_path / ".dvcignore")
    for name in ("plain", "marked"):
        (tmp_path / "src" / "sub").mkdir(parents=True, exist_ok=True)
        (tmp_path / "src" / "a.txt").write_text("hello")
        (tmp_path / "src" / "sub" / "b.txt").write_text("world")
        (tmp_path / "src").rename(tmp_path / name)
    with io.atomic_dir(tmp_path / "marked", force=True) as tmp:
        shutil.copytree(tmp_path / "plain", tmp, dirs_exist_ok=True)
    assert io.is_marked(tmp_path / "marked")
    names = ("plain", "marked")
    Repo(str(tmp_path)).add([str(tmp_path / n) for n in names], no_commit=True)
    outs = [yaml.safe_load((tmp_path / f"{n}.dvc").read_text())["outs"][0] for n in names]
    assert outs[0]["md5"] == outs[1]["md5"] and outs[1]["nfiles"] == 2


def test_stale_checkpoints_are_discarded_file_by_file(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """`fit` discards only its own best/last.ckpt of another run, never the folder."""
    from preempt.training import fit

    monkeypatch.setattr(fit, "run_fingerprint", lambda params, store, init: {"run": "this one"})
    ckpt = tmp_path / "checkpoints"
    ckpt.mkdir()
    for name in ("best.ckpt", "last.ckpt", "mine.ckpt", "notes.txt"):
        (ckpt / name).write_text(name)
    fit._guard_checkpoints({}, None, ckpt)  # type: ignore[arg-type]
    assert sorted(p.name for p in ckpt.iterdir()) == ["mine.ckpt", "notes.txt"]
    assert json.loads((tmp_path / "checkpoints.json").read_text()) == {"run": "this one"}


# --- the commands ----------------------------------------------------------------------


@pytest.fixture
def no_work(monkeypatch: pytest.MonkeyPatch) -> None:
    """Any simulation, training or sweep fails the test: refusals come before the work."""

    def forbidden(*args: object, **kwargs: object) -> None:
        raise AssertionError("the work started before the output was checked")

    import preempt.sim.calibrate
    import preempt.sim.closed_loop
    import preempt.sim.collect
    import preempt.stages.ablation
    import preempt.stages.train
    import preempt.stages.zoo_train
    import preempt.training.crossfit

    monkeypatch.setattr(preempt.sim.collect, "run_units", forbidden)
    monkeypatch.setattr(preempt.sim.calibrate, "calibrate", forbidden)
    monkeypatch.setattr(preempt.sim.closed_loop, "closed_loop", forbidden)
    monkeypatch.setattr(preempt.stages.train, "run_one", forbidden)
    monkeypatch.setattr(preempt.stages.zoo_train, "run_one", forbidden)
    monkeypatch.setattr(preempt.stages.ablation.subprocess, "run", forbidden)
    monkeypatch.setattr(preempt.training.crossfit, "cross_fit", forbidden)


def _argv(command: str, out: Path, tmp_path: Path) -> list[str]:
    """The command with `out` as its output folder (all else harmless, in tmp_path)."""
    p = ["--params", str(PARAMS)]
    return {
        "fetch": ["fetch", "--out", str(out), *p],
        "preprocess": ["preprocess", "--raw", str(tmp_path / "raw"), "--out", str(out), *p],
        "collect": ["collect", "--out", str(out), "--attempts", "1", "--episodes", "0", *p],
        "train": [
            "train", "--store", str(tmp_path / "store"), "--out", str(out),
            "--work-dir", str(tmp_path / "w"), "--metrics", str(tmp_path / "m.json"),
            "--live-dir", str(tmp_path / "live"), *p,
        ],
        "zoo_train": [
            "zoo_train", "gru", "--store", str(tmp_path / "store"), "--out", str(out),
            "--metrics", str(tmp_path / "m"), *p,
        ],
        "ablation": [
            "ablation", "--store", str(tmp_path / "store"), "--runs", str(out),
            "--work-dir", str(tmp_path / "w"), *p,
        ],
        "ablation-work": [
            "ablation", "--store", str(tmp_path / "store"), "--runs", str(tmp_path / "runs"),
            "--work-dir", str(out), *p,
        ],
        "crossfit": [
            "crossfit", "gru", "--store", str(tmp_path / "store"), "--out", str(out),
            "--work-dir", str(tmp_path / "w"), *p,
        ],
        "crossfit_extra": [
            "crossfit_extra", "gru", "--store", str(tmp_path / "store"), "--out", str(out),
            "--base-models", str(tmp_path / "base"), "--work-dir", str(tmp_path / "w"), *p,
        ],
        "sim_closed_loop": [
            "sim_closed_loop", "--raw", str(tmp_path / "raw"), "--model-dir", str(out),
            "--out", str(tmp_path / "cl.json"), "--episodes", str(tmp_path / "e.csv"), *p,
        ],
        "sim_closed_loop-raw": [
            "sim_closed_loop", "--raw", str(tmp_path / "raw"), "--model-dir",
            str(tmp_path / "model"), "--preemptive-raw", str(out),
            "--out", str(tmp_path / "cl.json"), "--episodes", str(tmp_path / "e.csv"), *p,
        ],
    }[command]  # fmt: skip


COMMANDS = [
    "fetch",
    "preprocess",
    "collect",
    "train",
    "zoo_train",
    "ablation",
    "ablation-work",
    "crossfit",
    "crossfit_extra",
    "sim_closed_loop",
    "sim_closed_loop-raw",
]


@pytest.mark.usefixtures("no_work")
@pytest.mark.parametrize("command", COMMANDS)
def test_a_users_folder_given_as_output_survives(
    command: str,
    user_dir: Path,
    tmp_path: Path,
    refused,  # type: ignore[no-untyped-def]
) -> None:
    before = _files(user_dir)
    message = refused(_argv(command, user_dir, tmp_path), user_dir)
    assert "--force" in message
    assert _files(user_dir) == before and _siblings(user_dir) == []


@pytest.mark.usefixtures("no_work")
@pytest.mark.parametrize("command", COMMANDS)
def test_a_file_given_as_output_is_untouched_even_with_force(
    command: str,
    tmp_path: Path,
    refused,  # type: ignore[no-untyped-def]
) -> None:
    target = tmp_path / "thesis.pdf"
    target.write_bytes(b"%PDF precious")
    for force in ([], ["--force"]):
        refused([*_argv(command, target, tmp_path), *force], target)
        assert target.read_bytes() == b"%PDF precious"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["thesis.pdf"]


@pytest.fixture(scope="module")
def synthetic(tmp_path_factory: pytest.TempPathFactory) -> SyntheticDataset:
    return make_dataset(tmp_path_factory.mktemp("synthetic"), seed=0)


def test_fetch_and_preprocess_replace_their_own_outputs_and_a_forced_folder(
    synthetic: SyntheticDataset,
    tmp_path: Path,
    user_dir: Path,
    monkeypatch: pytest.MonkeyPatch,
    refused,  # type: ignore[no-untyped-def]
) -> None:
    params = config.load_params(PARAMS)
    params["data"]["source"] |= {
        "repo_url": "https://example.invalid/o/Preemptive-BT_WRS-Bearing-Data",
        "commit": synthetic.commit,
        "archive_url": "{repo_url}/archive/{commit}.tar.gz",
        "manifest": str(synthetic.manifest),
        "timeout_s": 1,
    }
    path = tmp_path / "params.yaml"
    path.write_text(yaml.safe_dump(params))
    monkeypatch.setenv("PREEMPT_DATA_MIRROR", str(synthetic.mirror))
    raw, store = tmp_path / "raw", tmp_path / "store"
    fetch = ["fetch", "--params", str(path), "--out"]
    assert main([*fetch, str(raw)]) == 0 and io.is_marked(raw)
    assert main([*fetch, str(raw)]) == 0  # its own output: replaced without --force
    before = _files(user_dir)
    refused([*fetch, str(user_dir), "--force"], user_dir)  # someone's files: never (issue 28)
    assert _files(user_dir) == before
    checkout = tmp_path / "checkout"  # a `dvc checkout` copy: fetch's own files, no marker
    checkout.mkdir()
    for rel, data in _files(raw).items():
        if rel != MARKER:
            (checkout / rel).parent.mkdir(parents=True, exist_ok=True)
            (checkout / rel).write_bytes(data)
    assert main([*fetch, str(checkout), "--force"]) == 0 and io.is_marked(checkout)

    preprocess = ["preprocess", "--raw", str(raw), "--params", str(path), "--out"]
    assert main([*preprocess, str(store)]) == 0 and io.is_marked(store)
    assert main([*preprocess, str(store)]) == 0
    refused([*preprocess, str(raw)], raw)  # the input is never the output
    refused([*preprocess, str(tmp_path), "--force"], tmp_path)  # nor a folder holding it


@pytest.mark.usefixtures("no_work")
@pytest.mark.parametrize(
    ("flags", "says"),
    [
        (["--attempts", "-1"], "--attempts must be >= 0"),
        (["--episodes", "-3"], "--episodes must be >= 0"),
        (["--workers", "0"], "--workers must be >= 1"),
        (["--noise-mm", "nan"], "--noise-mm must be a finite SD"),
        (["--noise-mm", "inf"], "--noise-mm must be a finite SD"),
        (["--noise-mm", "-0.5"], "--noise-mm must be a finite SD"),
        (["--attempts", "0", "--episodes", "0"], "nothing to simulate"),
        (["--policy", "preemptive"], "needs --model"),
        (["--model", "missing.pt"], "--model missing.pt: no such file"),
        (["--shard", "2", "--shards", "2"], "--shard must be in"),
        (["--shard", "0"], "--shard needs --shard-out"),
    ],
)
def test_collect_checks_its_arguments_before_simulating(
    flags: list[str], says: str, user_dir: Path, caplog: pytest.LogCaptureFixture
) -> None:
    before = _files(user_dir)
    with caplog.at_level(logging.ERROR):
        assert main(["collect", "--out", str(user_dir), "--params", str(PARAMS), *flags]) == 2
    (error,) = [r.getMessage() for r in caplog.records if r.levelno >= logging.ERROR]
    assert says in error and "\n" not in error
    assert _files(user_dir) == before


def test_collect_needs_an_out_unless_sharding(caplog: pytest.LogCaptureFixture) -> None:
    with caplog.at_level(logging.ERROR):
        assert main(["collect", "--params", str(PARAMS)]) == 2
    assert "--out is required" in caplog.text


def test_sim_calibration_writes_its_files_into_a_folder_and_keeps_the_rest(
    user_dir: Path,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    refused,  # type: ignore[no-untyped-def]
) -> None:
    """Its --out is a folder of two named files: never replaced, only those written."""
    import preempt.sim.calibrate

    summary = {"levels": [], "r50_mm": None}
    monkeypatch.setattr(preempt.sim.calibrate, "calibrate", lambda *a, **k: ([], summary))
    before = _files(user_dir)
    assert main(["sim_calibration", "--out", str(user_dir), "--params", str(PARAMS)]) == 0
    after = _files(user_dir)
    assert {k: after[k] for k in before} == before
    assert set(after) - set(before) == {"calibration.csv", "calibration.json"}

    target = tmp_path / "thesis.pdf"
    target.write_bytes(b"%PDF")
    refused(["sim_calibration", "--out", str(target), "--params", str(PARAMS)], target)
    argv = ["sim_calibration", "--out", str(user_dir), "--render", str(target)]
    refused([*argv, "--params", str(PARAMS)], target)
    assert target.read_bytes() == b"%PDF"


def test_ablation_replaces_its_runs_folder_only_after_the_sweep(
    user_dir: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """--force allows replacing --runs, but only a finished sweep does: an interrupted one
    leaves it as it was; the work dir is emptied and marked before the sweep."""
    import preempt.stages.ablation

    class StopError(Exception):
        pass

    seen = []
    work = tmp_path / "work"

    def sweep(cmd: list[str], **kwargs: object) -> None:
        seen.append((sorted(_files(user_dir)), sorted(_files(work))))
        raise StopError

    monkeypatch.setattr(preempt.stages.ablation.subprocess, "run", sweep)
    before = _files(user_dir)
    argv = ["ablation", "--store", str(tmp_path / "store"), "--runs", str(user_dir)]
    argv += ["--work-dir", str(work)]
    with pytest.raises(StopError):
        main([*argv, "--params", str(PARAMS), "--force"])
    assert seen == [(sorted(before), [MARKER])]
    assert _files(user_dir) == before
