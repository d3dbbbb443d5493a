"""The stopping policy's per-step decision against the paper's fixed threshold.

`preempt.detect.online.OnlineDetector` decides each sample with
`preempt.detect.rule.step_code` (plain Python: a numpy call costs more than the
arithmetic). The makespan-optimal stopping rule (`preempt.analysis.stopping`) replaces it
with `StoppingPolicy.decide(t, p_success, p_failure)`: one lookup of the precomputed
abort band at the step's time and two comparisons. Both are timed on the same 100k
seeded steps (times over a 72 s attempt, probabilities uniform), one call per step as
the robot makes it; the band is built from durations shaped like the training
experiment's (successes ~18.5 s with a long tail, failures ~68 s).

- `policy_decide_us`: one `decide` call (µs); goal: adds < 10 µs to the 0.03 ms step.
- `policy_vs_fixed_rule`: the fixed rule's step over the policy's (baseline / value).
- `policy_band_build_ms`: building the band once (at start-up or per V iteration).
- `online_push_policy_us`: one `OnlineDetector.push` (incremental seeded untrained paper
  FCN, one torch thread, steady state after the first window) with the stopping policy,
  against the same push with the paper's rule (`baseline`), timed in turn on the same
  samples; `online_push_policy_added_us` is the difference. The policy's band is set to
  never abort (same grid and code path: lookup, band check, commit check) so every push
  asks it, as the paper's rule is asked at every undecided output.
"""

from __future__ import annotations

import dataclasses
import time
from typing import Any

import numpy as np

from benchmarks.common import best_of, entry, sized
from preempt import config
from preempt.analysis import stopping
from preempt.detect.rule import step_code
from preempt.paths import PROJECT_ROOT

STEPS = 100_000
PUSHES = 2000


def _policy() -> stopping.StoppingPolicy:
    rng = np.random.default_rng(0)
    short = rng.normal(18.5, 0.4, 120)
    success = np.sort(np.concatenate([short, rng.uniform(25, 70, 21)]))
    failure = np.sort(rng.normal(68.3, 0.4, 109))
    settings = stopping.Settings("any", 0.9, 0.0, dt_s=0.02, t_max_s=72.0)
    return stopping.build(stopping.Durations(success, failure), 50.0, settings)


def _steady_push_us(det: Any, ft: np.ndarray, window: int) -> float:
    """Mean steady-state push time (µs) of `det` over `ft` after its first window."""
    det.reset()
    for x in ft[:window]:  # fill the first window (not timed)
        det.push(x)
    t0 = time.perf_counter()
    for x in ft[window:]:  # the robot's loop: one push per sample
        det.push(x)
    elapsed = (time.perf_counter() - t0) / (ft.shape[0] - window) * 1e6
    assert det.decision is None  # every push asked its rule or policy
    return elapsed


def _online(policy: stopping.StoppingPolicy, pushes: int, rounds: int) -> list[dict[str, Any]]:
    """The paper's rule and the policy in the same network's detector, timed in turn
    (best of `rounds` each, so a busy machine disturbs both alike), one torch thread."""
    import torch

    from preempt.detect.incremental import make_stepper
    from preempt.detect.online import OnlineDetector
    from preempt.detect.rule import DecisionRule
    from preempt.detect.scorer import untrained_scorer

    params = config.load_params(PROJECT_ROOT / "params.yaml")
    scorer = untrained_scorer(params["model"]["net"], seed=0)
    rule = DecisionRule(window=scorer.window, start="first_sample")
    asking = dataclasses.replace(policy, lo=np.full_like(policy.lo, np.inf))
    paper = OnlineDetector(make_stepper(scorer), rule)
    with_policy = OnlineDetector(
        make_stepper(scorer), rule, policy=asking, sample_period_s=policy.dt_s
    )
    ft = np.random.default_rng(0).normal(0.0, 1.0, size=(scorer.window + pushes, 6))
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        paper_us = policy_us = float("inf")
        for _ in range(rounds):
            paper_us = min(paper_us, _steady_push_us(paper, ft, scorer.window))
            policy_us = min(policy_us, _steady_push_us(with_policy, ft, scorer.window))
    finally:
        torch.set_num_threads(threads)
    return [
        entry("online_push_policy_us", policy_us, "us", paper_us, paper_us / policy_us),
        entry("online_push_policy_added_us", policy_us - paper_us, "us"),
    ]


def run(tiny: bool = False) -> list[dict[str, Any]]:
    steps, repeat = sized(tiny, STEPS, 1_000), sized(tiny, 5, 1)
    rng = np.random.default_rng(1)
    t = (rng.uniform(7.0, 72.0, steps)).tolist()
    pf = rng.uniform(0.0, 1.0, steps)
    ps = (1.0 - pf).tolist()
    pf = pf.tolist()
    t0 = time.perf_counter()
    policy = _policy()
    build_ms = (time.perf_counter() - t0) * 1e3
    decide = policy.decide

    def with_policy() -> None:
        for a, b, c in zip(t, ps, pf, strict=True):
            decide(a, b, c)

    def with_fixed() -> None:
        for b, c in zip(ps, pf, strict=True):
            step_code(b, c, 0.9)

    policy_us = best_of(with_policy, repeat) / steps * 1e6
    fixed_us = best_of(with_fixed, repeat) / steps * 1e6
    return [
        entry("policy_decide_us", policy_us, "us"),
        entry("fixed_rule_step_us", fixed_us, "us"),
        entry("policy_vs_fixed_rule", policy_us, "us", fixed_us, fixed_us / policy_us),
        entry("policy_added_us", policy_us - fixed_us, "us"),
        entry("policy_band_build_ms", build_ms, "ms"),
        *_online(policy, sized(tiny, PUSHES, 50), sized(tiny, 7, 1)),
    ]
