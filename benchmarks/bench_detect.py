"""Detector benchmarks: the robot's per-sample update and the offline evaluation.

All on one thread (`torch.set_num_threads(1)`, restored afterwards), with a seeded
untrained paper FCN (timing does not depend on the weights).

- `detect_online_latency_ms`: one `OnlineDetector.push` (incremental FCN: new columns of
  conv1, conv2, the pooled stream, then the dense layers), steady state after the first
  window. The robot's budget is 20 ms per sample.
- `detect_online_vs_full_window`: the same push against the same detector with the
  full-window fallback (the network re-run on the whole 350-sample window per sample),
  side by side; goal ratio >= 4.
- `detect_offline_vs_naive`: every step of all reactive-verification attempts through
  the offline detector (one `forward_stream` pass per attempt, the rule vectorised)
  against classifying each window separately (one forward per window, timed on a seeded
  random sample of the windows and scaled to all of them, since the full naive run takes
  minutes); goal ratio >= 10 and the whole evaluation <= 10 s. Attempts come from
  data/store if present, else the mirror, else synthetic streams of the real lengths'
  range (818-3573 samples).
"""

from __future__ import annotations

import logging
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from benchmarks.common import best_of, entry, sized
from preempt import config
from preempt.paths import PROJECT_ROOT

log = logging.getLogger(__name__)

N_REACTIVE = 241
NAIVE_SAMPLE = 400


def _reactive_store(params: dict[str, Any], tiny: bool) -> tuple[Any, str]:
    """(store, where from) holding the reactive attempts (a few synthetic ones if `tiny`)."""
    from preempt.data.contact import ContactRule
    from preempt.data.fetch import Source, fetch, mirror_from_env
    from preempt.data.preprocess import Settings, build_store
    from preempt.data.store import Store

    if tiny:
        return _synthetic_store(3), "synthetic, tiny"
    store_dir = PROJECT_ROOT / "data" / "store"
    if (store_dir / "store.json").is_file():
        return Store.load(store_dir), "data/store"
    mirror = mirror_from_env() or PROJECT_ROOT.parent / "shared" / "datasets"
    data = params["data"]
    if mirror.is_dir():
        source = Source.from_params(data["source"])
        source = Source(**{**source.__dict__, "manifest": PROJECT_ROOT / source.manifest})
        with tempfile.TemporaryDirectory() as tmp:
            fetch(source, Path(tmp) / "raw", mirror)
            exps = {"reactive": data["experiments"]["reactive"]}
            settings = Settings(experiments=exps, contact=ContactRule.from_params(data))
            return build_store(Path(tmp) / "raw", settings), "mirror"
    return _synthetic_store(), "synthetic"


def _synthetic_store(count: int = N_REACTIVE) -> Any:
    """`count` random-walk attempts of the real lengths' range, contact at sample 380."""
    import pandas as pd

    from preempt.data.store import Store

    rng = np.random.default_rng(0)
    n = rng.integers(818, 3574, size=count)
    offsets = np.concatenate([[0], np.cumsum(n)])
    ft = np.cumsum(rng.normal(0, 0.3, size=(int(offsets[-1]), 6)), axis=0).astype(np.float32)
    attempts = pd.DataFrame(
        {
            "experiment": "reactive",
            "file": [f"synthetic/{k}.csv" for k in range(count)],
            "start_time": pd.Timestamp("2022-09-12", tz="UTC"),
            "n_samples": n,
            "duration_s": (n - 1) * 0.02,
            "success": np.arange(count) % 2 == 0,
            "contact_index": 380,
            "contact_time_s": 380 * 0.02,
        }
    )
    t = np.concatenate([np.arange(k) * 0.02 for k in n])
    return Store(attempts, ft, t, np.full((ft.shape[0], 2), np.nan, np.float32), offsets)


def _online(scorer: Any, ft: np.ndarray, full_steps: int, repeat: int) -> list[dict[str, Any]]:
    from preempt.detect.incremental import make_stepper
    from preempt.detect.online import OnlineDetector
    from preempt.detect.rule import DecisionRule

    rule = DecisionRule(window=scorer.window, start="first_sample")

    def per_push(incremental: bool, samples: np.ndarray) -> float:
        det = OnlineDetector(make_stepper(scorer, incremental), rule)
        for x in samples[: scorer.window]:  # fill the first window (not timed)
            det.push(x)
        steady = samples[scorer.window :]
        t0 = time.perf_counter()
        for x in steady:  # the robot's loop: one push per sample
            det.push(x)
        return (time.perf_counter() - t0) / steady.shape[0]

    inc = min(per_push(True, ft) for _ in range(repeat))
    full = min(per_push(False, ft[: scorer.window + full_steps]) for _ in range(repeat))
    return [
        entry("detect_online_latency_ms", inc * 1e3, "ms", baseline=20.0, ratio=0.02 / inc),
        entry(
            "detect_online_vs_full_window", inc * 1e3, "ms", baseline=full * 1e3, ratio=full / inc
        ),
    ]


def _offline(params: dict[str, Any], scorer: Any, tiny: bool) -> list[dict[str, Any]]:
    import torch

    from preempt.data.windows import WindowIndex
    from preempt.detect.offline import decide
    from preempt.detect.rule import DecisionRule

    store, where = _reactive_store(params, tiny)
    ids = store.ids("reactive")
    rule = DecisionRule(window=scorer.window)
    offline = best_of(lambda: decide(store, ids, scorer, rule), repeat=sized(tiny, 2, 1))
    index = WindowIndex.build(store, ids, length=scorer.window)
    rng = np.random.default_rng(0)
    sample = sized(tiny, NAIVE_SAMPLE, 20)
    pick = rng.choice(len(index), size=min(sample, len(index)), replace=False)
    windows = index.gather(pick).transpose(0, 2, 1)  # (k, 6, window)

    def naive() -> None:
        with torch.no_grad():
            for w in windows:  # one window at a time: the naive evaluation
                scorer.window_probs(w[None])

    per_window = best_of(naive, repeat=sized(tiny, 2, 1)) / len(pick)
    naive_total = per_window * len(index)
    log.info(
        "offline detector on %d reactive attempts (%s): %d windows in %.2f s; naive %.3f ms "
        "per window -> %.1f s",
        len(ids),
        where,
        len(index),
        offline,
        per_window * 1e3,
        naive_total,
    )
    return [
        entry(
            "detect_offline_vs_naive",
            offline,
            "s",
            baseline=naive_total,
            ratio=naive_total / offline,
        )
    ]


def run(tiny: bool = False) -> list[dict[str, Any]]:
    import torch

    from preempt.detect.scorer import untrained_scorer

    params = config.load_params(PROJECT_ROOT / "params.yaml")
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        scorer = untrained_scorer(params["model"]["net"], seed=0)
        rng = np.random.default_rng(0)
        steps = sized(tiny, 3000, 100)
        ft = rng.normal(0.0, 1.0, size=(scorer.window + steps, 6)).astype(np.float32)
        online = _online(scorer, ft, sized(tiny, 600, 50), sized(tiny, 3, 1))
        return online + _offline(params, scorer, tiny)
    finally:
        torch.set_num_threads(threads)
