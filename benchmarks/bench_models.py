"""Training throughput of the FCN: whole-attempt (stream) steps against a per-window loader.

`train_fullyconv_vs_windowed`: windows per second trained (forward, loss, backward, SGD
step; the paper FCN and optimiser) by the chosen formulation (`sampling=stream`: one
convolutional pass over a fixed-length segment of 8,192 samples of the permuted attempts,
every window of it in the loss) against a plain per-window DataLoader (batches of 256
random windows copied out of the attempts), same model, measured in interleaved ~1 s
bursts in this run (best burst of each). `train_stream_whole_attempts_windows_s`: the
stream step on groups of 4 whole attempts (the input shape varies per step).
`train_paper_sampling_windows_s`: the paper-exact sampling (256 random windows of 4
attempts per step, convolutions shared).
`train_paper_config_wall_min`: 250 x the wall time of one real Lightning epoch (every
stride-1 window of every training attempt once, plus validation) of the paper
configuration, i.e. the estimated wall time of the full paper training on this machine.

Data: the real Store (`data/store`) when it exists, otherwise attempts of the real
training experiment's size (250 attempts, 572,074 samples, as in the dataset), random.
`--tiny`: 20 random attempts of 1,200 samples, one short burst each.
"""

from __future__ import annotations

import itertools
import logging
import time
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np
import pandas as pd
import torch
import torch.nn.functional as nnf

from benchmarks.common import entry, sized
from preempt import config
from preempt.models.fcn import DilatedFCN
from preempt.paths import PROJECT_ROOT
from preempt.training.data import TrainSteps, attempt_set, split, window_starts

log = logging.getLogger(__name__)
BURSTS = 5
SEGMENT = 8192  # conf/train/paper.yaml: train.segment
BURST_S = 1.0


def training_store(tiny: bool) -> tuple[Any, str]:
    """The training experiment's store (real when present), and where it came from."""
    path = PROJECT_ROOT / "data" / "store"
    if (path / "store.json").exists() and not tiny:
        from preempt.data.store import Store

        return Store.load(path), "real store"
    n, samples = sized(tiny, 250, 20), sized(tiny, 572_074, 20 * 1200)
    rng = np.random.default_rng(0)
    lengths = rng.multinomial(samples - n * 1200, np.full(n, 1 / n)) + 1200
    offsets = np.concatenate([[0], np.cumsum(lengths)])
    attempts = pd.DataFrame(
        {
            "experiment": "training",
            "success": np.arange(n) % 9 >= 4,  # 139 / 250 successes, near the real 141
            "contact_index": rng.integers(100, 400, n),
            "n_samples": lengths,
        }
    )
    ft = rng.normal(size=(int(offsets[-1]), 6)).astype(np.float32)
    return SimpleNamespace(attempts=attempts, ft=ft, offsets=offsets), f"synthetic, {n} attempts"


def _interleaved(steps: dict[str, Any], bursts: int, burst_s: float) -> dict[str, float]:
    """Windows/s of each step function: the best of `bursts` `burst_s` bursts, the methods
    taking turns, so that load from other processes disturbs all of them alike (and the
    best burst is the least disturbed, as in `benchmarks.common.best_of`)."""
    best = dict.fromkeys(steps, 0.0)
    for step in steps.values():
        step()  # warm-up
    for _ in range(bursts):
        for name, step in steps.items():
            n, t0 = 0, time.perf_counter()
            while time.perf_counter() - t0 < burst_s:
                n += step()
            best[name] = max(best[name], n / (time.perf_counter() - t0))
    return best


def run(tiny: bool = False) -> list[dict[str, Any]]:
    torch.manual_seed(0)
    store, source = training_store(tiny)
    att = attempt_set(store, "training", 350)
    train_idx, _ = split(att, 0.2, seed=0)
    train = att.subset(train_idx)
    model = DilatedFCN()
    opt = torch.optim.SGD(model.parameters(), lr=1e-3, momentum=0.125)

    def sgd(logits: torch.Tensor, y: torch.Tensor) -> int:
        loss = nnf.cross_entropy(logits, y, reduction="sum") / 256
        opt.zero_grad()
        loss.backward()
        opt.step()
        return len(y)

    def make_steps(sampling: str, segment: int | None = None) -> Any:
        steps = TrainSteps(train, 350, 1, sampling, 4, 256, seed=0, epoch=0, segment=segment)
        it = itertools.count()

        def step() -> int:
            b = steps[next(it) % len(steps)]
            return sgd(model.window_logits(b["x"][None], b["starts"]), b["y"])

        return step

    starts, owner = window_starts(train, 350, 1)
    ft = torch.from_numpy(train.ft)
    labels = torch.from_numpy(train.failure[owner])

    class Windows(torch.utils.data.Dataset):
        def __len__(self) -> int:
            return len(starts)

        def __getitem__(self, i: int) -> tuple[torch.Tensor, torch.Tensor]:
            s = int(starts[i])
            return ft[s : s + 350].T, labels[i]

    loader = iter(torch.utils.data.DataLoader(Windows(), batch_size=256, shuffle=True))

    def per_window() -> int:
        x, y = next(loader)
        return sgd(model(x), y)

    rates = _interleaved(
        {
            "stream": make_steps("stream", SEGMENT),
            "groups": make_steps("stream"),
            "windows": make_steps("windows"),
            "plain": per_window,
        },
        bursts=sized(tiny, BURSTS, 1),
        burst_s=sized(tiny, BURST_S, 0.05),
    )
    stream, exact, windowed = rates["stream"], rates["windows"], rates["plain"]
    groups = rates["groups"]

    epoch_s = _one_lightning_epoch(store)
    log.info(
        "%s: stream %.0f (whole-attempt groups %.0f), exact-sampling %.0f, per-window %.0f "
        "windows/s; epoch %.1f s",
        source,
        stream,
        groups,
        exact,
        windowed,
        epoch_s,
    )
    return [
        entry("train_fullyconv_vs_windowed", stream, "windows/s", windowed, stream / windowed),
        entry(
            "train_stream_whole_attempts_windows_s",
            groups,
            "windows/s",
            windowed,
            groups / windowed,
        ),
        entry("train_paper_sampling_windows_s", exact, "windows/s", windowed, exact / windowed),
        entry("train_paper_config_wall_min", 250 * epoch_s / 60, "min"),
    ]


def _one_lightning_epoch(store: Any) -> float:
    """Wall seconds of one epoch (train + validation) of the paper configuration."""
    import tempfile

    from preempt.training.fit import fit

    params = config.compose(["train.trainer.max_epochs=1"])
    with tempfile.TemporaryDirectory() as tmp:
        metrics, _ = fit(params, store, Path(tmp), progress=False)
    return float(metrics["fit_wall_s"])
