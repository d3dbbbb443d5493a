"""The simulator against the closed forms (property tests on random parameter sets)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from preempt.makespan import formulas
from preempt.makespan.params import MakespanInputError, PreemptiveParams, ReactiveParams
from preempt.makespan.simulate import (
    OutcomeType,
    simulate_outcomes,
    simulate_preemptive,
    simulate_reactive,
)

EPISODES = 40_000
Z = 4.5  # standard errors: a false alarm once in ~150,000 checks


@st.composite
def preemptive_params(draw) -> PreemptiveParams:
    w = np.array(draw(st.lists(st.floats(0.01, 1.0), min_size=6, max_size=6)))
    w[0] += 0.2  # keep P_TP away from 0 so an episode ends in reasonable time
    p = w / w.sum()
    times = draw(st.lists(st.floats(1.0, 100.0), min_size=3, max_size=3))
    return PreemptiveParams(*(float(x) for x in p), *times)


@settings(max_examples=25, deadline=None, derandomize=True)
@given(p=preemptive_params(), seed=st.integers(0, 2**31 - 1))
def test_preemptive_simulation_matches_continuous_form(p: PreemptiveParams, seed: int) -> None:
    mc = simulate_preemptive(p, EPISODES, seed=seed)
    expected = formulas.preemptive_makespan(p, 0.0)
    assert abs(mc.mean_s - expected) < Z * mc.se_s


@settings(max_examples=15, deadline=None, derandomize=True)
@given(
    ps=st.floats(0.05, 1.0),
    mts=st.floats(1.0, 100.0),
    mtf=st.floats(1.0, 100.0),
    step=st.sampled_from([0.0, 0.5, 1.0]),
)
def test_reactive_simulation_matches_discrete_form(ps, mts, mtf, step) -> None:
    p = ReactiveParams(ps, mts, mtf)
    mc = simulate_reactive(p, EPISODES, seed=7, step_s=step)
    assert abs(mc.mean_s - formulas.reactive_makespan(p, step)) < Z * mc.se_s
    assert mc.mean_attempts == pytest.approx(1 / ps, rel=0.05)


def test_regimes_in_simulation() -> None:
    for mtn in (20.0, 45.0, 70.0):  # valid, >= MTS, >= both
        p = PreemptiveParams(0.3, 0.05, 0.25, 0.05, 0.15, 0.2, 40.0, 60.0, mtn)
        mc = simulate_preemptive(p, 100_000, seed=3)
        assert abs(mc.mean_s - formulas.preemptive_makespan(p, 0.0)) < Z * mc.se_s


def test_seeded_and_deterministic(preemptive_params) -> None:
    a = simulate_preemptive(preemptive_params, 10_000, seed=11)
    b = simulate_preemptive(preemptive_params, 10_000, seed=11)
    c = simulate_preemptive(preemptive_params, 10_000, seed=12)
    assert a.mean_s == b.mean_s and a.mean_s != c.mean_s


def test_resampled_dwell_times(reactive_params) -> None:
    rng = np.random.default_rng(0)
    fails = rng.uniform(10.0, 30.0, size=300)  # not exponential: mean 20, any shape works
    succ = np.full(50, 35.0)
    p = ReactiveParams(reactive_params.p_success, float(succ.mean()), float(fails.mean()))
    mc = simulate_reactive(p, 100_000, seed=5, measured={"success": succ, "failure": fails})
    assert abs(mc.mean_s - formulas.reactive_makespan(p, 0.0)) < Z * mc.se_s
    # Constant success durations: the variance comes from failures only, so it is smaller
    # than with exponential dwells.
    expo = simulate_reactive(p, 100_000, seed=5)
    assert mc.se_s < expo.se_s


def test_measured_arrays_checked(reactive_params) -> None:
    with pytest.raises(MakespanInputError, match="empty"):
        simulate_reactive(reactive_params, 100, measured={"failure": []})
    with pytest.raises(MakespanInputError, match="finite"):
        simulate_reactive(reactive_params, 100, measured={"failure": [1.0, np.nan]})


def test_bad_simulation_arguments(reactive_params) -> None:
    with pytest.raises(MakespanInputError, match="episodes"):
        simulate_reactive(reactive_params, 1)
    with pytest.raises(MakespanInputError, match="step_s"):
        simulate_reactive(reactive_params, 100, step_s=-1.0)
    with pytest.raises(MakespanInputError, match="ends the episode"):
        simulate_outcomes([OutcomeType("f", 1.0, 3.0, False)], 100)


def test_catastrophic_outcome_type() -> None:
    # Two terminal types: success (p .4, 30 s) and broken (p .1, 5 s); failures (.5, 20 s).
    types = [
        OutcomeType("success", 0.4, 30.0, True),
        OutcomeType("broken", 0.1, 5.0, True),
        OutcomeType("failure", 0.5, 20.0, False),
    ]
    mc = simulate_outcomes(types, 200_000, seed=2)
    expected = (0.4 * 30 + 0.1 * 5 + 0.5 * 20) / 0.5
    assert abs(mc.mean_s - expected) < Z * mc.se_s


def test_preemptive_resampled_negative_times(preemptive_params) -> None:
    rng = np.random.default_rng(1)
    neg = rng.uniform(7.5, 40.0, size=200)  # classification never before 7.5 s
    p = PreemptiveParams(**{**preemptive_params.as_dict(), "mtn_s": float(neg.mean())})
    mc = simulate_preemptive(p, 100_000, seed=4, measured={"negative": neg})
    assert abs(mc.mean_s - formulas.preemptive_makespan(p, 0.0)) < Z * mc.se_s


def test_simulation_without_validity_rule() -> None:
    p = PreemptiveParams(0.3, 0.05, 0.25, 0.05, 0.15, 0.2, 30.0, 60.0, 36.0)  # MTN >= MTS
    mc = simulate_preemptive(p, 100_000, seed=8, apply_validity=False)
    eq1_chain = formulas.preemptive_makespan(p, 0.0, apply_validity=False)
    assert abs(mc.mean_s - eq1_chain) < Z * mc.se_s
    assert abs(formulas.preemptive_makespan(p, 0.0) - eq1_chain) > 10 * mc.se_s
