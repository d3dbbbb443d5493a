"""Every output path checked before any work, nothing lost (issue 28, the outputs).

`preempt.outpaths.check` first (each refusal, then hypothesis over how an output and an
input can relate: equal, nested, holding, apart, each also through a symlink), then each
reproduction of the red team as a command: exit 2, one error line, and what was at the
path (a FIFO, a symlink, a device, an input, the project) left as it was. Last, SIGTERM
in the middle of a download leaves no temporary behind.
"""

from __future__ import annotations

import http.server
import os
import shutil
import signal
import stat
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest
import yaml
from builders import params_file
from hypothesis import given, settings
from hypothesis import strategies as st

from preempt import outpaths
from preempt.cli import main
from preempt.data.synthetic import SyntheticDataset, make_dataset
from preempt.io import MARKER, MARKER_CONTENT, OutputError
from preempt.paths import CONF_DIR, PROJECT_ROOT

PARAMS = PROJECT_ROOT / "params.yaml"
SCORES = PROJECT_ROOT / "examples" / "scores.csv"
BREAKEVEN = [
    "makespan", "breakeven", "--p-success", "0.6", "--catch-rate", "0.85",
    "--false-abort-rate", "0.1", "--mts", "20", "--mtf", "45", "--mtn", "8",
]  # fmt: skip

#: the shared `refused` fixture (tests/conftest.py): run a command that must refuse
Refused = Callable[[list[str], object], str]


def _snapshot(folder: Path) -> dict[str, bytes | str]:
    """Every entry under `folder`: a file's bytes, a link's target, a folder's name."""
    found: dict[str, bytes | str] = {}
    for p in sorted(folder.rglob("*")):
        rel = p.relative_to(folder).as_posix()
        if p.is_symlink():
            found[rel] = f"-> {os.readlink(p)}"
        elif p.is_file():
            found[rel] = p.read_bytes()
        else:
            found[rel] = stat.filemode(p.lstat().st_mode)
    return found


def _mark(folder: Path) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    (folder / MARKER).write_text(yaml.safe_dump(MARKER_CONTENT))


def _device(path: Path) -> Path:
    """A character device like /dev/null at `path` (only root may make one)."""
    if os.geteuid() != 0:
        pytest.skip("making a device node needs root")
    os.mknod(path, stat.S_IFCHR | 0o666, os.makedev(1, 3))
    return path


def _unwritable(tmp_path: Path) -> Path:
    """A folder no file can be created in (root ignores modes: /sys's kernel folders)."""
    if os.geteuid() != 0:
        folder = tmp_path / "read_only"
        folder.mkdir(mode=0o500)
        return folder
    folder = Path("/sys/kernel")
    try:
        with tempfile.TemporaryFile(dir=folder):
            pytest.skip(f"{folder} is writable here")
    except OSError:
        return folder


# --- preempt.outpaths -------------------------------------------------------------------


def test_a_file_output_replaces_only_a_regular_file(tmp_path: Path) -> None:
    fifo, link, target = tmp_path / "fifo", tmp_path / "link", tmp_path / "target"
    os.mkfifo(fifo)
    target.write_text("kept")
    link.symlink_to(target)
    for path, kind in ((fifo, "a FIFO"), (link, "a symlink"), (tmp_path, "a folder")):
        with pytest.raises(OutputError, match=kind):
            outpaths.check({"--out": path})
    assert stat.S_ISFIFO(fifo.lstat().st_mode) and link.is_symlink()
    assert target.read_text() == "kept"
    (tmp_path / "old.json").write_text("{}")
    outpaths.check({"--out": tmp_path / "old.json", "--new": tmp_path / "new" / "a.json"})


def test_a_device_is_never_an_output(tmp_path: Path) -> None:
    device = _device(tmp_path / "null")
    with pytest.raises(OutputError, match="a character device"):
        outpaths.check({"--counts": device})
    assert stat.S_ISCHR(device.lstat().st_mode)


def test_outputs_need_paths_of_their_own(tmp_path: Path) -> None:
    one = tmp_path / "one.json"
    with pytest.raises(OutputError, match=r"--md .*--json"):
        outpaths.check({"--json": one, "--md": tmp_path / "sub" / ".." / "one.json"})
    with pytest.raises(OutputError, match=r"--out .*--file"):
        outpaths.check({"--file": tmp_path / "out" / "a.json"}, {"--out": tmp_path / "out"})


def test_a_folder_output_is_never_the_working_folder_or_above_it(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    work = tmp_path / "project" / "src"
    work.mkdir(parents=True)
    _mark(tmp_path / "project")
    monkeypatch.chdir(work)
    for out in (work, work.parent, tmp_path):
        with pytest.raises(OutputError, match="working folder"):
            outpaths.check(dirs={"--out": out}, force=True)


def test_force_replaces_only_a_folder_of_the_commands_own_files(tmp_path: Path) -> None:
    out = tmp_path / "out"
    (out / "sub").mkdir(parents=True)
    (out / "a.csv").write_text("a")
    (out / "sub" / "b.csv").write_text("b")
    writes = ("a.csv", "sub/b.csv", "sub/c.csv")
    outpaths.check(dirs={"--out": out}, force=True, writes=writes)
    (out / "sub" / "notes.txt").write_text("mine")
    with pytest.raises(OutputError, match=r"'sub/notes\.txt'"):
        outpaths.check(dirs={"--out": out}, force=True, writes=writes)
    (out / "sub" / "notes.txt").unlink()
    (out / "empty").mkdir()
    with pytest.raises(OutputError, match="'empty/'"):
        outpaths.check(dirs={"--out": out}, force=True, writes=writes)
    with pytest.raises(OutputError, match="pass --force"):
        outpaths.check(dirs={"--out": out}, writes=writes)  # io's rule, unchanged


def test_a_symlink_loop_is_one_line(tmp_path: Path) -> None:
    loop = tmp_path / "loop"
    loop.symlink_to(loop)
    with pytest.raises(OutputError, match=r"--out .*cannot be resolved"):
        outpaths.check({"--out": loop / "x.json"})
    with pytest.raises(OutputError, match=r"input .*cannot be resolved"):
        outpaths.check({"--out": tmp_path / "x.json"}, inputs=[loop / "in.csv"])


@pytest.mark.parametrize("path", ["/", ".", "..", "a/.."])
def test_an_output_names_a_file(path: str) -> None:
    with pytest.raises(OutputError, match="names no file"):
        outpaths.check_name("--out", path)


def test_an_over_long_or_unwritable_output_is_refused_before_the_work(tmp_path: Path) -> None:
    with pytest.raises(OutputError, match="shorter name"):
        outpaths.check({"--plot": tmp_path / ("x" * 240 + ".png")})
    deep = Path(tmp_path, *["d" * 200] * 25, "plot.png")
    with pytest.raises(OutputError, match="shorter one"):
        outpaths.check({"--plot": deep})
    with pytest.raises(OutputError, match="cannot be written"):
        outpaths.check({"--plot": _unwritable(tmp_path) / "plot.png"})


RELATIONS = ("equal", "inside", "holds", "apart")


@settings(max_examples=80, deadline=None)
@given(
    relation=st.sampled_from(RELATIONS),
    input_is_folder=st.booleans(),
    output_is_folder=st.booleans(),
    output_linked=st.booleans(),
    input_linked=st.booleans(),
)
def test_an_output_never_touches_an_input_however_the_paths_are_spelled(
    relation: str,
    input_is_folder: bool,
    output_is_folder: bool,
    output_linked: bool,
    input_linked: bool,
) -> None:
    """Refused exactly when the output is, is inside, or holds the input, whether either
    path goes through a symlink (`L` -> the base folder) or not."""
    if relation == "inside" and not input_is_folder:
        relation = "equal"  # nothing is inside a file
    with tempfile.TemporaryDirectory() as name:
        base = Path(name).resolve()
        (base / "x" / "y").mkdir(parents=True)
        (base / "x" / "y" / "f.csv").write_text("input")
        (base / "L").symlink_to(base)
        source = Path("x/y") if input_is_folder else Path("x/y/f.csv")
        out = {
            "equal": source,
            "inside": source / "new.json",
            "holds": Path("x"),
            "apart": Path("x/z.json"),
        }[relation]
        given_input = (base / "L" if input_linked else base) / source
        given_output = (base / "L" if output_linked else base) / out
        before = _snapshot(base)
        flags = {"--out": given_output}
        call = (
            (lambda: outpaths.check(dirs=flags, inputs=[given_input]))
            if output_is_folder
            else (lambda: outpaths.check(flags, inputs=[given_input]))
        )
        if relation == "apart":
            call()
        else:
            with pytest.raises(OutputError, match="the input"):
                call()
        assert _snapshot(base) == before


# --- the commands ------------------------------------------------------------------------


def test_threshold_never_writes_over_its_scores_a_fifo_a_link_or_a_device(
    tmp_path: Path, refused: Refused
) -> None:
    scores = tmp_path / "S.csv"
    shutil.copy(SCORES, scores)
    fifo, link = tmp_path / "fifo.yaml", tmp_path / "link.yaml"
    os.mkfifo(fifo)
    link.symlink_to(scores)
    for out in (scores, fifo, link, tmp_path / "sub" / ".." / "S.csv"):
        refused(["threshold", str(scores), "--counts", str(out)], out)
    refused(["threshold", str(scores), "--plot", str(scores)], scores)
    assert scores.read_bytes() == SCORES.read_bytes() and os.readlink(link) == str(scores)
    assert stat.S_ISFIFO(fifo.lstat().st_mode)


def test_threshold_never_turns_a_device_into_yaml(tmp_path: Path, refused: Refused) -> None:
    device = _device(tmp_path / "null")
    refused(["threshold", str(SCORES), "--counts", str(device)], device)
    assert stat.S_ISCHR(device.lstat().st_mode)


def _report(tmp_path: Path, **outs: Path) -> list[str]:
    paths = {k: tmp_path / f"results.{k}" for k in ("json", "md", "metrics", "headline")}
    paths.update(outs)
    argv = ["report", "--params", str(PARAMS)]
    for key, path in paths.items():
        argv += [f"--{key}", str(path)]
    return argv


def test_report_outputs_never_replace_an_input_or_each_other(
    tmp_path: Path, refused: Refused
) -> None:
    stats = tmp_path / "stats.json"
    stats.write_text('{"kept": true}\n')
    argv = [*_report(tmp_path, json=stats), "--input", f"experiment_stats={stats}"]
    refused(argv, stats)
    one = tmp_path / "one.json"
    refused(_report(tmp_path, json=one, md=one, metrics=one, headline=one), one)
    assert stats.read_text() == '{"kept": true}\n' and not one.exists()


def test_preprocess_never_writes_its_store_over_its_inputs(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, refused: Refused
) -> None:
    rawm = tmp_path / "rawm"
    for role in ("t", "r"):
        (rawm / role).mkdir(parents=True)
        (rawm / role / "a.csv").write_text(f"attempt of {role}\n")
    _mark(rawm)  # as fetch's data/raw is
    before = _snapshot(rawm)
    monkeypatch.chdir(tmp_path)
    experiments = ["--experiment", "training=rawm/t", "--experiment", "reactive=rawm/r"]
    preprocess = ["preprocess", "--raw", ".", "--params", str(PARAMS), *experiments, "--out"]
    refused([*preprocess, "rawm"], "rawm")
    refused([*preprocess, "rawm/t/store"], "rawm/t")
    assert _snapshot(rawm) == before


def test_preprocess_reads_experiments_only_under_raw(tmp_path: Path, refused: Refused) -> None:
    raw, outside = tmp_path / "data" / "raw", tmp_path / "elsewhere"
    (raw / "tr").mkdir(parents=True)
    outside.mkdir()
    (outside / "a.csv").write_text("not the dataset's\n")
    (raw / "link").symlink_to(outside)
    preprocess = ["preprocess", "--raw", str(raw), "--params", str(PARAMS)]
    out = ["--out", str(tmp_path / "store")]
    for folder in (os.path.relpath(outside, raw), "link", "tr/../../../elsewhere"):
        refused([*preprocess, "--experiment", f"training={folder}", *out], "outside --raw")
    twice = ["--experiment", "training=tr", "--experiment", "reactive=./tr"]
    refused([*preprocess, *twice, *out], "training=tr")
    assert not (tmp_path / "store").exists()


@pytest.fixture(scope="module")
def dataset(tmp_path_factory: pytest.TempPathFactory) -> SyntheticDataset:
    return make_dataset(tmp_path_factory.mktemp("synthetic"), seed=0)


def _fetch_params(folder: Path, dataset: SyntheticDataset, manifest: Path, **source: str) -> Path:
    """params.yaml whose data.source names the synthetic archive's commit and `manifest`."""
    source = {
        "repo_url": "https://example.invalid/o/Preemptive-BT_WRS-Bearing-Data",
        "commit": dataset.commit,
        "archive_url": "{repo_url}/archive/{commit}.tar.gz",
        "manifest": str(manifest),
        "timeout_s": 30,
        **source,
    }
    return params_file(folder, {"data": {"source": source}})


def test_fetch_never_deletes_its_manifest_or_the_project(
    tmp_path: Path, dataset: SyntheticDataset, monkeypatch: pytest.MonkeyPatch, refused: Refused
) -> None:
    project = tmp_path / "project"
    manifest = project / "data" / "checksums" / dataset.manifest.name
    manifest.parent.mkdir(parents=True)
    shutil.copy(dataset.manifest, manifest)
    (project / "README.md").write_text("the project\n")
    params = _fetch_params(project, dataset, manifest.relative_to(project))
    monkeypatch.chdir(project)
    monkeypatch.setenv("PREEMPT_DATA_MIRROR", str(dataset.mirror))
    before = _snapshot(project)
    fetch = ["fetch", "--params", str(params), "--force", "--out"]
    refused([*fetch, "data"], "data/checksums")
    refused([*fetch, str(project)], project)  # it holds the inputs, and is the cwd
    refused([*fetch, str(dataset.mirror)], dataset.archive.name)  # nor the mirror
    preprocess = ["preprocess", "--raw", "data", "--params", str(PARAMS), "--force", "--out"]
    refused([*preprocess, str(project)], "working folder")
    assert _snapshot(project) == before
    assert main([*fetch, "data/raw"]) == 0 and (project / "data" / "raw" / "LICENSE").is_file()


def test_figure_output_names_a_file(refused: Refused) -> None:
    for out in ("/", "..", "."):
        refused(["figure", "fig1_sequence", "--params", str(PARAMS), "--out", out], repr(out))


def test_a_plot_that_cannot_be_written_is_one_line(tmp_path: Path, refused: Refused) -> None:
    long = tmp_path / ("p" * 240 + ".png")
    refused([*BREAKEVEN, "--plot", str(long)], "shorter name")
    blocked = _unwritable(tmp_path) / "plot.png"
    refused([*BREAKEVEN, "--plot", str(blocked)], blocked)
    refused(["threshold", str(SCORES), "--plot", str(blocked)], blocked)


def test_the_metrics_stages_keep_inputs_and_outputs_apart(tmp_path: Path, refused: Refused) -> None:
    store, stats = tmp_path / "store", tmp_path / "stats.json"
    store.mkdir()
    stats.write_text("{}\n")
    one = tmp_path / "one.json"
    common = ["--store", str(store), "--params", str(PARAMS), "--experiment-stats", str(stats)]
    common += ["--headline", str(tmp_path / "headline.json")]
    refused(["detect", *common, "--out", str(one), "--decisions", str(one)], one)
    refused(["detect", *common, "--out", str(stats), "--decisions", str(one)], stats)
    refused(
        ["experiment_stats", "--store", str(store), "--params", str(PARAMS), "--out", str(store)],
        store,
    )
    stage = ["makespan", "stage", "--stats", str(stats), "--params", str(PARAMS)]
    stage += ["--placeholder-predictor", "--headline", str(tmp_path / "h.json")]
    refused([*stage, "--metrics", str(one), "--sweep", str(one)], one)
    refused([*stage, "--metrics", str(stats), "--sweep", str(tmp_path / "s.csv")], stats)
    assert stats.read_text() == "{}\n" and list(store.iterdir()) == []
    assert sorted(p.name for p in tmp_path.iterdir()) == ["stats.json", "store"]


def test_the_tools_refuse_outputs_that_are_not_theirs(tmp_path: Path, refused: Refused) -> None:
    inside_conf = CONF_DIR / "params_copy.yaml"
    refused(["compose_params", "--out", str(inside_conf)], CONF_DIR)
    assert not inside_conf.exists()
    fifo = tmp_path / "dvc.yaml"
    os.mkfifo(fifo)
    refused(["figure_stages", "--dvc", str(fifo), "--params", str(PARAMS)], "a FIFO")
    sweep = tmp_path / "sweep"
    (sweep / "0").mkdir(parents=True)
    (sweep / "0" / "metrics.json").write_text("{}\n")
    (sweep / "summary.csv").symlink_to(sweep / "0" / "metrics.json")
    refused(["train_aggregate", str(sweep), "--out", str(sweep)], "a symlink")
    assert (sweep / "0" / "metrics.json").read_text() == "{}\n"


def test_validate_quotes_a_file_name_that_would_fake_lines(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    evil = tmp_path / "a.csv\nforged.csv:7: a problem that is not there\nb.csv"
    evil.write_text("")
    assert main(["validate", "--no-progress", str(evil)]) == 1
    (line,) = capsys.readouterr().out.splitlines()
    assert line.startswith(repr(str(evil)) + ":") and "\\n" in line


# --- SIGTERM ---------------------------------------------------------------------------


@pytest.fixture
def stalled_server() -> Iterator[str]:
    """A local HTTP server that sends the first MiB of a 64 MiB archive, then stalls."""
    release = threading.Event()

    class Stall(http.server.BaseHTTPRequestHandler):
        def do_GET(self) -> None:
            self.send_response(200)
            self.send_header("Content-Length", str(64 << 20))
            self.end_headers()
            self.wfile.write(b"\0" * (1 << 20))
            self.wfile.flush()
            release.wait(60)

        def log_message(self, *args: object) -> None:
            pass

    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), Stall)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        yield f"http://127.0.0.1:{server.server_address[1]}/archive.tar.gz"
    finally:
        release.set()
        server.shutdown()
        server.server_close()
        thread.join()


def _signalled_mid_download(
    tmp_path: Path, dataset: SyntheticDataset, server: str, signum: int
) -> tuple[int, Path, Path]:
    """Start `preempt fetch` from `server`, send `signum` once its download has bytes on
    disk; its exit status, its output's folder and its params."""
    params = _fetch_params(tmp_path, dataset, dataset.manifest, archive_url=server)
    work = tmp_path / "work"
    work.mkdir()
    env = {k: v for k, v in os.environ.items() if k != "PREEMPT_DATA_MIRROR"}
    env |= {"NO_PROXY": "127.0.0.1", "no_proxy": "127.0.0.1"}
    argv = [sys.executable, "-m", "preempt.cli", "fetch", "--params", str(params)]
    child = subprocess.Popen([*argv, "--out", str(work / "raw")], env=env)
    try:
        deadline = time.monotonic() + 120
        while not any(p.stat().st_size for p in work.glob(".raw.*.tmp/.download-*")):
            assert child.poll() is None and time.monotonic() < deadline, "no download began"
            time.sleep(0.05)
        child.send_signal(signum)
        return child.wait(60), work, params
    finally:
        child.kill()
        child.wait()


def test_sigterm_mid_download_leaves_no_temporary(
    tmp_path: Path, dataset: SyntheticDataset, stalled_server: str
) -> None:
    status, work, _ = _signalled_mid_download(tmp_path, dataset, stalled_server, signal.SIGTERM)
    assert status == 128 + signal.SIGTERM
    assert list(work.iterdir()) == []


def test_a_killed_download_is_removed_by_the_next_fetch(
    tmp_path: Path,
    dataset: SyntheticDataset,
    stalled_server: str,
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """SIGKILL runs no handler: the download is left inside the output's temporary, which
    names its dead writer, so the next fetch of that output removes it (it used to lie
    beside the output as a `.download-*` that nothing removed)."""
    status, work, params = _signalled_mid_download(
        tmp_path, dataset, stalled_server, signal.SIGKILL
    )
    assert status == -signal.SIGKILL
    (left,) = work.iterdir()
    assert left.name.startswith(".raw.") and left.name.endswith(".tmp")
    monkeypatch.setenv("PREEMPT_DATA_MIRROR", str(dataset.mirror))
    assert main(["fetch", "--params", str(params), "--out", str(work / "raw")]) == 0
    assert [p.name for p in work.iterdir()] == ["raw"]
