"""How close one training epoch of the paper FCN comes to the machine's matrix-multiply peak.

`train_epoch_flops_vs_matmul_peak`: the achieved FLOP rate (GFLOP/s) of the paper's
training steps (conf/train/paper.yaml: `sampling=stream`, one forward + loss + backward +
SGD step per `segment` samples of the permuted training attempts, every window of the
segment in the loss; the model and optimiser of conf/model/paper_fcn.yaml, torch's
default threads, deterministic algorithms as `fit` sets them) against `torch.matmul` of
two MATMUL_N x MATMUL_N float32 squares (the baseline, GFLOP/s), timed in turn in this
run (best of ROUNDS each); ratio = achieved / peak. The steps are the first STEPS of the
epoch's real `TrainSteps` (every step has the same shape), not a whole Lightning epoch:
no validation, logging or checkpointing is in it. FLOPs are counted from the architecture
(`stream_macs`: every layer of `forward_stream` as a convolution over the segment, the
dense layer a dilated one), training = 3 x forward (backward: gradients of inputs and of
weights), 2 FLOPs per multiply-accumulate. `train_epoch_gflop`: those FLOPs for the
whole epoch (its number of steps from `TrainSteps` at the paper's config);
`train_epoch_compute_s`: the epoch's steps at the measured step time.
`train_epoch_flops_1_thread_vs_matmul_peak`: the same on one torch thread (as `make test`
and `train.threads=1` run), STEPS_ONE_THREAD steps, against the one-thread matmul. Data
as in `bench_models` (data/store, else random attempts of the real size). `--tiny`: 20
random attempts, segments of 1,024 samples, 2 steps (1 on one thread), 128 x 128 squares.
"""

from __future__ import annotations

import logging
import os
import time
from typing import Any

import torch
import torch.nn.functional as nnf

from benchmarks.bench_models import training_store
from benchmarks.common import entry, sized
from preempt import config
from preempt.models.fcn import DilatedFCN
from preempt.models.registry import build_optimizer
from preempt.training.data import TrainSteps, attempt_set, split
from preempt.training.fit import build_model

log = logging.getLogger(__name__)
STEPS = 16
STEPS_ONE_THREAD = 3
ROUNDS = 3
MATMUL_N = 2048


def stream_macs(model: DilatedFCN, samples: int) -> int:
    """Multiply-accumulates of one `forward_stream` pass over `samples` samples."""
    length, macs = samples, 0
    for conv in model.convs:
        length -= conv.dilation[0] * (conv.kernel_size[0] - 1)
        macs += length * conv.out_channels * conv.in_channels * conv.kernel_size[0]
    length -= model.pool - 1  # the stride-1 max-pool: no multiplies
    length -= model.pool * (model.pooled_len - 1)  # the dense layer as a dilated convolution
    macs += length * model.dense.out_features * model.dense.in_features
    return macs + length * model.out.out_features * model.out.in_features


def matmul_gflops(n: int, repeat: int = 3) -> float:
    """Best float32 GFLOP/s of `torch.matmul` on two n x n squares (2 n^3 FLOPs each)."""
    gen = torch.Generator().manual_seed(0)
    a, b = torch.randn(n, n, generator=gen), torch.randn(n, n, generator=gen)
    out = torch.empty(n, n)
    torch.matmul(a, b, out=out)  # warm-up
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        torch.matmul(a, b, out=out)
        best = min(best, time.perf_counter() - t0)
    return 2 * n**3 / best / 1e9


def _train_steps(params: dict[str, Any], tiny: bool) -> TrainSteps:
    """The paper configuration's training steps of epoch 0."""
    tcfg, window = params["train"], int(params["data"]["window"])
    store, source = training_store(tiny)
    att = attempt_set(store, tcfg["experiment"], window)
    train_idx, _ = split(att, float(tcfg["val_fraction"]), seed=int(params["seed"]))
    stride = int(tcfg["train_stride"] or params["model"]["train_stride"])
    log.info("bench_flops: %s", source)
    return TrainSteps(
        att.subset(train_idx),
        window,
        stride,
        str(tcfg["sampling"]),
        int(tcfg["attempts_per_step"]),
        int(tcfg["batch_size"]),
        seed=int(params["seed"]),
        epoch=0,
        segment=tcfg["segment"],
    )


def _step_seconds(params: dict[str, Any], steps: TrainSteps, count: int) -> float:
    """Mean wall seconds of one training step over the first `count` steps (after one
    warm-up step), the way `WindowLitModule.training_step` computes its loss."""
    torch.manual_seed(int(params["seed"]))
    model = build_model(params)
    opt = build_optimizer(params["model"]["optimizer"])(model.parameters())
    batch_size = int(params["train"]["batch_size"])

    def one(i: int) -> None:
        b = steps[i % len(steps)]
        logits = model.window_logits(b["x"][None], b["starts"])
        loss = nnf.cross_entropy(logits, b["y"], reduction="sum") / batch_size
        opt.zero_grad()
        loss.backward()
        opt.step()

    one(0)
    t0 = time.perf_counter()
    for i in range(count):
        one(i)
    return (time.perf_counter() - t0) / count


def _rates(
    params: dict[str, Any], steps: TrainSteps, count: int, rounds: int, n: int
) -> tuple[float, float]:
    """(best step seconds, best matmul GFLOP/s), timed in turn so load disturbs both alike."""
    step_s, peak = float("inf"), 0.0
    for _ in range(rounds):
        peak = max(peak, matmul_gflops(n))
        step_s = min(step_s, _step_seconds(params, steps, count))
    return step_s, peak


def run(tiny: bool = False) -> list[dict[str, Any]]:
    # the paper's configuration (tiny: segments of 1,024 samples)
    params = config.compose(sized(tiny, [], ["train.segment=1024"]))
    steps = _train_steps(params, tiny)
    segment = int(steps[0]["x"].shape[-1])
    model = build_model(params)
    step_gflop = 3 * 2 * stream_macs(model, segment) / 1e9
    deterministic = torch.are_deterministic_algorithms_enabled()
    threads = torch.get_num_threads()
    torch.use_deterministic_algorithms(bool(params["train"]["deterministic"]))
    n = sized(tiny, MATMUL_N, 128)
    try:
        step_s, peak = _rates(params, steps, sized(tiny, STEPS, 2), sized(tiny, ROUNDS, 1), n)
        torch.set_num_threads(1)
        one_s, one_peak = _rates(params, steps, sized(tiny, STEPS_ONE_THREAD, 1), 1, n)
    finally:
        torch.use_deterministic_algorithms(deterministic)
        torch.set_num_threads(threads)
    achieved, one = step_gflop / step_s, step_gflop / one_s
    log.info(
        "%d steps per epoch of %d samples, %.3f GFLOP each (fwd+bwd), %.1f ms per step: "
        "%.2f GFLOP/s against a matmul peak of %.1f GFLOP/s on %d threads",
        len(steps),
        segment,
        step_gflop,
        step_s * 1e3,
        achieved,
        peak,
        threads,
    )
    log.info("one thread: %.1f ms per step, %.2f GFLOP/s (matmul %.1f)", one_s * 1e3, one, one_peak)
    # two threads lose several-fold when other work holds a core: say how busy the box was
    load = f"1-min load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores at the end"
    return [
        entry("train_epoch_flops_vs_matmul_peak", achieved, "GFLOP/s", peak, achieved / peak, load),
        entry(
            "train_epoch_flops_1_thread_vs_matmul_peak", one, "GFLOP/s", one_peak, one / one_peak
        ),
        entry("train_epoch_gflop", step_gflop * len(steps), "GFLOP"),
        entry("train_epoch_compute_s", step_s * len(steps), "s"),
    ]
