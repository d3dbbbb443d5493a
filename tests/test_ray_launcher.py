"""The Ray launcher (`hydra/launcher=ray`, src/hydra_plugins/preempt_ray_launcher).

A local Ray head (a `ray.init` of 2 CPUs in a process of its own, loopback only, its own
temp folder) runs a 3-job multirun of tests/ray_launcher_app.py, launched from the command
line with its address as a cluster's would be; it must give what Hydra's basic launcher
gives: the same result.json and task config in each job's folder. No network: Ray binds
to 127.0.0.1 (RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER=0 is Ray's single-machine mode) and sends
no usage stats. The head's `ray.shutdown()` stops it, and no process of it may remain.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from hydra import compose, initialize_config_dir

from preempt.paths import CONF_DIR, PROJECT_ROOT

pytestmark = pytest.mark.slow  # integration: a local Ray head and a multirun on it

APP = PROJECT_ROOT / "tests" / "ray_launcher_app.py"
SWEEP = ["seed=0,1,2", "+episodes=2000"]
#: Ray on loopback only, no usage stats, and never a cluster named by the caller's shell
ENV = os.environ | {"RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER": "0", "RAY_USAGE_STATS_ENABLED": "0"}
ENV.pop("RAY_ADDRESS", None)
TARGET = "hydra_plugins.preempt_ray_launcher.ray_launcher.RayLauncher"


def process_table() -> dict[int, int]:
    """pid -> parent pid of every live process (zombies count as gone)."""
    table = {}
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except (FileNotFoundError, ProcessLookupError):
            continue
        if fields[0] != "Z":
            table[int(stat.parent.name)] = int(fields[1])
    return table


def descendants(root: int) -> set[int]:
    """The live processes below `root` (Ray's workers start their own sessions, so a
    process group would miss them; their parent is the head's raylet)."""
    table, found, frontier = process_table(), set(), {root}
    while frontier:
        frontier = {pid for pid, ppid in table.items() if ppid in frontier} - found
        found |= frontier
    return found


#: the head: a local Ray started by `ray.init`, shut down (all its processes) when stdin closes
HEAD = """
import sys, ray
ctx = ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False, _temp_dir=sys.argv[1])
print(ctx.address_info["gcs_address"], flush=True)
sys.stdin.read()
ray.shutdown()
"""


@pytest.fixture(scope="module")
def ray_head() -> Iterator[dict[str, Any]]:
    """A local Ray head of 2 CPUs in its own session: its address and process id."""
    temp = tempfile.mkdtemp(prefix="ray-", dir="/tmp")  # short: Ray's socket paths
    proc = subprocess.Popen(
        [sys.executable, "-c", HEAD, temp],
        env=ENV,
        cwd=temp,
        start_new_session=True,
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
    )
    seen: set[int] = set()
    try:
        assert proc.stdout is not None
        address = proc.stdout.readline().strip()
        assert address.startswith("127.0.0.1:"), f"the Ray head did not start: {address!r}"
        yield {"address": address, "pid": proc.pid, "seen": seen}
        seen |= descendants(proc.pid)
    finally:
        proc.communicate(timeout=60)  # closes stdin: ray.shutdown() stops every process
        shutil.rmtree(temp, ignore_errors=True)
    left = seen & set(process_table())
    assert seen and not left, f"processes of the Ray head outlived it: {sorted(left)}"


def multirun(
    cwd: Path, sweep_dir: str, *overrides: str, p_success: float = 0.6
) -> subprocess.CompletedProcess[str]:
    """The app's 3-job sweep, as a command line (how a user runs one) in `cwd`, into the
    relative `sweep_dir` (Ray's workers run elsewhere: the launcher must resolve it)."""
    cmd = [sys.executable, str(APP), "-m", *SWEEP, f"+p_success={p_success}"]
    cmd += [f"hydra.sweep.dir={sweep_dir}", *overrides]
    return subprocess.run(cmd, env=ENV, cwd=cwd, capture_output=True, text=True, timeout=120)


def job_files(sweep_dir: Path) -> list[dict[str, Any]]:
    """Per job (0, 1, 2): its result.json and its task config and overrides, as text."""
    jobs = []
    for num in range(3):
        job = sweep_dir / str(num)
        jobs.append(
            {
                "result": json.loads((job / "result.json").read_text()),
                "config": (job / ".hydra" / "config.yaml").read_text(),
                "overrides": (job / ".hydra" / "overrides.yaml").read_text(),
            }
        )
    return jobs


@pytest.mark.parametrize("name", ["ray", "ray_cluster"])
def test_launcher_configs_select_our_plugin(name: str) -> None:
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base=None):
        cfg = compose("config", [f"hydra/launcher={name}"], return_hydra_config=True)
    launcher = cfg.hydra.launcher
    assert launcher._target_ == TARGET
    assert launcher.ray.init.address == {"ray": None, "ray_cluster": "auto"}[name]
    assert launcher.ray.remote.num_cpus >= 1


def test_ray_multirun_equals_the_basic_launcher(ray_head: dict[str, Any], tmp_path: Path) -> None:
    basic = multirun(tmp_path, "basic")
    assert basic.returncode == 0, basic.stderr[-3000:]
    on_ray = multirun(
        tmp_path,
        "ray",
        "hydra/launcher=ray",
        f"hydra.launcher.ray.init.address={ray_head['address']}",
    )
    assert on_ray.returncode == 0, on_ray.stderr[-3000:]
    assert "3 of 3 jobs done" in on_ray.stdout + on_ray.stderr

    local, remote = job_files(tmp_path / "basic"), job_files(tmp_path / "ray")
    # the basic launcher runs the jobs in the app's process; Ray in the head's workers
    assert {j["result"].pop("parent") for j in local} == {os.getpid()}
    workers = {j["result"].pop("parent") for j in remote}
    assert workers and workers <= descendants(ray_head["pid"])
    assert remote == local
    assert [j["result"]["seed"] for j in remote] == [0, 1, 2]
    for job in remote:  # a real estimate: within 3 % of Eq. 9 at 2,000 episodes
        assert job["result"]["monte_carlo_s"] == pytest.approx(job["result"]["eq9_s"], rel=0.03)


def test_scanning_the_plugin_does_not_import_ray() -> None:
    """Every Hydra app (and DVC's composition) scans hydra_plugins: it must stay cheap."""
    code = (
        "import sys; from hydra.core.plugins import Plugins; from hydra.plugins.launcher "
        "import Launcher; names = [p.__name__ for p in Plugins.instance().discover(Launcher)]; "
        "print('RayLauncher' in names, 'ray' in sys.modules)"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert done.stdout.split() == ["True", "False"]


def test_a_failing_job_fails_the_multirun(ray_head: dict[str, Any], tmp_path: Path) -> None:
    failed = multirun(
        tmp_path,
        "ray",
        "hydra/launcher=ray",
        f"hydra.launcher.ray.init.address={ray_head['address']}",
        p_success=0,  # numpy refuses a geometric of p = 0, in every job
    )
    assert failed.returncode != 0
    assert "ValueError" in failed.stderr
