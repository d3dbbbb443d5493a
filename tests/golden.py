"""The golden byte check: every output hash of the CI-sized pipeline against a committed file.

`dvc repro` records the md5 of every output (a folder's `.dir` hash covers each file in
it) in the lock it writes, so the lock of the CI-sized run is the list to compare. The
committed golden file holds those hashes; `make golden` rewrites it (in the commit that
changes results), and `make test` fails naming each output whose bytes differ.

Outputs that are not yet a deterministic function of their deps (wall-clock fields,
Lightning checkpoints, Hydra job logs) are listed in the golden file with the reason, so
the check skips exactly them and nothing else; the pipeline split (issue 24) empties that
list by moving timings out of hashed outputs.

Training is bit for bit reproducible on one machine, not across CPUs: the float kernels
(oneDNN, MKL) pick their vector code and so their rounding by the CPU, and the weights of
the CI-sized training differ in the last bits between two machine types (decision
0043). The golden file therefore holds one set of hashes per kind of float arithmetic,
named by `numerics_probe` (a few training steps of the paper's FCN, hashed): the check
compares with this machine's set where the file has one, else with the main set.
Evaluation rounds by the thread count too, so every set is that of one thread (make
test's environment, which the pipeline test sets for its `dvc repro`).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import yaml

GOLDEN = Path(__file__).with_name("golden_ci_outputs.json")


def lock_outputs(lock: Path) -> dict[str, str]:
    """Every output path of a dvc.lock with its md5 (a folder's hash ends in `.dir`)."""
    stages = yaml.safe_load(lock.read_text())["stages"]
    hashes: dict[str, str] = {}
    for stage in stages.values():
        for out in stage.get("outs", []):
            hashes[out["path"]] = out["md5"]
    return dict(sorted(hashes.items()))


def numerics_probe() -> str:
    """A name for this machine's float arithmetic: the hash of the paper FCN's weights
    after a few one-thread SGD steps on fixed data (the kernels the pipeline trains with)."""
    import hashlib

    import numpy as np
    import torch

    from preempt.models.fcn import DilatedFCN

    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        torch.manual_seed(0)
        net = DilatedFCN(dropout=0.0)
        optimiser = torch.optim.SGD(net.parameters(), lr=1e-3, momentum=0.125)
        rng = np.random.default_rng(0)
        x = torch.from_numpy(rng.standard_normal((16, 6, net.window), dtype=np.float32))
        y = torch.from_numpy(rng.integers(0, 2, 16))
        for _ in range(3):
            optimiser.zero_grad()
            torch.nn.functional.cross_entropy(net(x), y).backward()
            optimiser.step()
        digest = hashlib.md5()
        for tensor in net.state_dict().values():
            digest.update(tensor.detach().numpy().tobytes())
        return digest.hexdigest()[:12]
    finally:
        torch.set_num_threads(threads)


def read_golden(path: Path = GOLDEN) -> dict[str, Any]:
    """The committed golden file: {"outputs": {path: md5}, "probe": the numerics they were
    recorded with (None: not recorded), "machines": {probe: {path: md5}} for other
    numerics, "unhashed": {path: reason}}."""
    return json.loads(path.read_text())


def expected_outputs(golden: dict[str, Any], probe: str | None) -> tuple[dict[str, str], str]:
    """The hashes to compare with on a machine whose numerics are `probe`, and their name."""
    machines: dict[str, dict[str, str]] = golden.get("machines") or {}
    if probe is not None and probe != golden.get("probe") and probe in machines:
        return machines[probe], f"the set for numerics {probe}"
    return golden["outputs"], f"the main set (numerics {golden.get('probe') or 'not recorded'})"


def differences(
    actual: dict[str, str], golden: dict[str, Any], probe: str | None = None
) -> list[str]:
    """One line per output whose hash differs from the golden file's, or that is new or gone."""
    expected, _ = expected_outputs(golden, probe)
    unhashed = set(golden["unhashed"])
    lines = []
    for path in sorted(set(actual) | set(expected) | unhashed):
        if path in unhashed:
            if path not in actual:
                lines.append(f"{path}: listed as unhashed, but the pipeline no longer writes it")
            continue
        if path not in expected:
            lines.append(f"{path}: a new output, not in the golden file")
        elif path not in actual:
            lines.append(f"{path}: in the golden file, but the pipeline did not write it")
        elif actual[path] != expected[path]:
            lines.append(f"{path}: md5 {actual[path]}, golden {expected[path]}")
    return lines


def write_golden(
    actual: dict[str, str],
    unhashed: dict[str, str],
    path: Path = GOLDEN,
    *,
    probe: str | None = None,
    add_machine: bool = False,
) -> None:
    """Rewrite the golden file from a CI-sized run's output hashes, keeping `unhashed`.

    A change of results (`make golden`) makes this run the main set and drops the other
    machines' sets, which it made stale. `add_machine` (`make golden-machine`, same
    results on another CPU) only adds or replaces this machine's set."""
    outputs = {p: h for p, h in actual.items() if p not in unhashed}
    if add_machine:
        data = read_golden(path)
        if probe == data.get("probe"):
            data["outputs"] = outputs
        else:
            data["machines"] = dict(sorted({**data.get("machines", {}), probe: outputs}.items()))
    else:
        data = {"outputs": outputs, "probe": probe, "machines": {}}
    data["unhashed"] = dict(sorted(unhashed.items()))
    path.write_text(json.dumps(data, indent=1) + "\n")
