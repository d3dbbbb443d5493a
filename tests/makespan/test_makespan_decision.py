"""Deciding whether to preempt: posterior probability, saving, online flips."""

from __future__ import annotations

import numpy as np
import pytest

from preempt.makespan import formulas
from preempt.makespan.decision import Observations, decide, online_decisions
from preempt.makespan.params import MakespanInputError, PreemptiveParams


def _obs(counts, mts=40.0, mtf=60.0, mtn=20.0):
    return Observations.from_mapping(
        {"counts": counts, "times": {"mts_s": mts, "mtf_s": mtf, "mtn_s": mtn}}
    )


GOOD_PREDICTOR = {"tp": 300, "fn": 10, "tn": 400, "fp": 20, "ncs": 100, "ncf": 80}
ALL_ONE = {"tp": 1, "fn": 1, "tn": 1, "fp": 1, "ncs": 1, "ncf": 1}
BAD_PREDICTOR = {"tp": 100, "fn": 300, "tn": 100, "fp": 100, "ncs": 100, "ncf": 300}


def test_good_predictor_recommended() -> None:
    d = decide(_obs(GOOD_PREDICTOR), draws=5000, seed=1)
    assert d.recommend_preemption and d.p_preemption_faster > 0.99
    lo, hi = d.saving_interval_s
    assert 0 < lo < d.expected_saving_s < hi
    # The posterior mean saving is close to the plug-in saving at the observed frequencies.
    n = sum(GOOD_PREDICTOR.values())
    p = PreemptiveParams(
        **{f"p_{k}": v / n for k, v in GOOD_PREDICTOR.items()},
        mts_s=40.0, mtf_s=60.0, mtn_s=20.0,
    )  # fmt: skip
    plug_in = formulas.reactive_makespan(p.reactive()) - formulas.preemptive_makespan(p)
    assert d.expected_saving_s == pytest.approx(plug_in, rel=0.1)


def test_bad_predictor_not_recommended() -> None:
    d = decide(_obs(BAD_PREDICTOR, mtn=35.0), draws=5000, seed=1)
    assert not d.recommend_preemption and d.p_preemption_faster < 0.05
    assert d.expected_saving_s < 0


def test_few_observations_are_uncertain() -> None:
    few = {"tp": 3, "fn": 0, "tn": 4, "fp": 0, "ncs": 1, "ncf": 1}
    d = decide(_obs(few), draws=5000, seed=0)
    many = decide(_obs({k: 100 * v for k, v in few.items()}), draws=5000, seed=0)
    width = d.saving_interval_s[1] - d.saving_interval_s[0]
    assert width > 3 * (many.saving_interval_s[1] - many.saving_interval_s[0])


def test_level_is_configurable() -> None:
    few = {"tp": 3, "fn": 0, "tn": 4, "fp": 0, "ncs": 1, "ncf": 1}
    d_lo = decide(_obs(few), draws=4000, seed=0, level=0.5)
    d_hi = decide(_obs(few), draws=4000, seed=0, level=0.999)
    assert d_lo.p_preemption_faster == d_hi.p_preemption_faster
    assert d_lo.recommend_preemption and not d_hi.recommend_preemption


@pytest.mark.parametrize(
    ("raw", "message"),
    [
        ({"counts": {}}, "'counts' and 'times'"),
        ({"counts": {"tp": 1, "xx": 2}, "times": {"mts_s": 1, "mtf_s": 1, "mtn_s": 1}},
         "unknown outcomes"),
        ({"counts": {"tp": -1}, "times": {"mts_s": 1, "mtf_s": 1, "mtn_s": 1}}, ">= 0"),
        ({"counts": ALL_ONE, "times": {"mts_s": 1, "mtf_s": 1}}, "mtn_s missing"),
        ({"counts": {"tp": 2}, "times": {"mts_s": 1, "mtf_s": 1, "mtn_s": 1}}, "mtf_s: n = 0"),
        ({"counts": {"tp": 1, "tn": 1}, "times": {"mts_s": 0, "mtf_s": 1, "mtn_s": 1}},
         "mts_s"),
        ({"counts": {"tp": 0}, "times": {"mts_s": 1, "mtf_s": 1, "mtn_s": 1}}, "no attempts"),
        ({"counts": ALL_ONE, "times": {"mts_s": 1, "mtf_s": 1, "mtn_s": {"mean": 1, "n": 0}}},
         "mtn_s: n = 0"),
        ({"counts": ALL_ONE, "times": {"mts_s": 1, "mtf_s": 1, "mtn_s": {"n": 3}}}, "mtn_s"),
    ],
)  # fmt: skip
def test_bad_observations(raw, message: str) -> None:
    with pytest.raises(MakespanInputError, match=message):
        Observations.from_mapping(raw)


def test_online_flips_when_evidence_accumulates() -> None:
    rng = np.random.default_rng(0)
    n = 200
    probs = np.array([v for v in GOOD_PREDICTOR.values()], dtype=float)
    outcomes = rng.choice(["tp", "fn", "tn", "fp", "ncs", "ncf"], size=n, p=probs / probs.sum())
    succ = np.isin(outcomes, ["tp", "fn", "ncs"])
    durations = np.where(succ, rng.exponential(40.0, n), rng.exponential(60.0, n))
    negative = np.where(np.isin(outcomes, ["tn", "fn"]), rng.exponential(20.0, n), np.nan)
    od = online_decisions(list(outcomes), durations, negative, draws=1000, seed=0)
    assert od.recommend.shape == (n,)
    assert not od.recommend[0]  # undefined (no MTN observed) or too uncertain at first
    assert od.recommend[-1]
    assert len(od.flips) >= 1 and od.recommend[od.flips[0]]
    records = od.as_records()
    assert records[-1]["recommend_preemption"] and records[od.flips[0]]["flip"]
    # The last online posterior agrees with the batch decision on the same attempts.
    counts = {o: int((outcomes == o).sum()) for o in GOOD_PREDICTOR}
    neg_mask = np.isin(outcomes, ["tn", "fn"])
    batch = decide(
        Observations.from_mapping(
            {
                "counts": counts,
                "times": {
                    "mts_s": float(durations[succ].mean()),
                    "mtf_s": float(durations[~succ].mean()),
                    "mtn_s": float(negative[neg_mask].mean()),
                },
            }
        ),
        draws=4000,
    )
    assert od.expected_saving_s[-1] == pytest.approx(batch.expected_saving_s, rel=0.15)


def test_online_bad_inputs() -> None:
    with pytest.raises(MakespanInputError, match="unknown"):
        online_decisions(["tp", "zz"], [1.0, 2.0], [np.nan, np.nan])
    with pytest.raises(MakespanInputError, match="durations_s"):
        online_decisions(["tp", "tn"], [1.0], [np.nan, 3.0])
    with pytest.raises(MakespanInputError, match="negative_s"):
        online_decisions(["tp", "tn"], [1.0, 2.0], None)
    with pytest.raises(MakespanInputError, match="negative_s"):
        online_decisions(["tp", "tn"], [1.0, 2.0], [np.nan, np.nan])
    with pytest.raises(MakespanInputError, match="draws"):
        online_decisions(["tp"], [1.0], draws=5)
