"""The online detector: incremental FCN = full-window forward; online = offline decisions."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
import torch
from builders import MEAN, STD, confident_scorer

from preempt.bt.robot import Classifier
from preempt.data.contact import ContactRule, detect_contact
from preempt.data.store import Store
from preempt.detect.incremental import FullWindowStepper, IncrementalFCN, make_stepper
from preempt.detect.offline import decide
from preempt.detect.online import OnlineDetector, StreamingContact
from preempt.detect.rule import DecisionRule
from preempt.detect.scorer import TorchScorer, build_net


def random_stream(n: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return (rng.normal(0.0, 1.0, size=(n, 6)) * STD + MEAN).astype(np.float32)


@pytest.mark.parametrize(
    "overrides",
    [
        {},  # the paper's FCN
        {"filters": [8, 8], "kernels": [2, 2], "dilations": [2, 4]},  # Khanna & Narayan's
        {"filters": [4, 6, 5], "kernels": [3, 2, 2], "dilations": [1, 2, 4], "pool": 3},
    ],
)
def test_incremental_fcn_equals_full_window_forward(
    paper_net: dict[str, Any], overrides: dict[str, Any]
) -> None:
    net = {**paper_net, **overrides, "window": 120 if overrides else 350}
    scorer = TorchScorer(build_net(net, seed=1), MEAN, STD)
    inc = IncrementalFCN(scorer)
    ft = random_stream(scorer.window + 200, seed=2)
    got = [inc.logits(x) for x in ft]
    assert all(g is None for g in got[: scorer.window - 1])
    logits = np.array(got[scorer.window - 1 :])
    windows = np.lib.stride_tricks.sliding_window_view(ft, scorer.window, axis=0)
    with torch.no_grad():
        x = (torch.from_numpy(np.ascontiguousarray(windows)) - torch.from_numpy(MEAN)[:, None]) / (
            torch.from_numpy(STD)[:, None]
        )
        ref = scorer.model(x).double().numpy()  # the per-window (Keras) forward pass
    assert logits.shape == ref.shape
    assert np.abs(logits - ref).max() <= 1e-5
    # and after a reset the same stream gives the same outputs
    inc.reset()
    again = np.array([inc.logits(x) for x in ft][scorer.window - 1 :])
    np.testing.assert_array_equal(again, logits)


def test_fallback_stepper_equals_window_probs(paper_net: dict[str, Any]) -> None:
    scorer = TorchScorer(build_net({**paper_net, "window": 60}, seed=0), MEAN, STD)
    assert isinstance(make_stepper(scorer), IncrementalFCN)
    fallback = make_stepper(scorer, incremental=False)
    assert isinstance(fallback, FullWindowStepper)
    ft = random_stream(90, seed=5)
    out = [fallback.push(x) for x in ft]
    assert all(o is None for o in out[:59])
    np.testing.assert_allclose(np.array(out[59:]), scorer.stream_probs(ft), atol=1e-6)


def test_gru_falls_back_to_full_window() -> None:
    net = {"_target_": "preempt.models.recurrent.GRUClassifier", "in_channels": 6, "window": 40}
    scorer = TorchScorer(build_net(net, seed=0), MEAN, STD)
    assert isinstance(make_stepper(scorer), FullWindowStepper)


def test_streaming_contact_equals_detect_contact() -> None:
    rng = np.random.default_rng(0)
    rule = ContactRule()
    for k in range(20):
        n = int(rng.integers(100, 700))
        fz = np.repeat(rng.normal(0, 0.7, size=n), 2)[:n].astype(np.float32)
        if k % 4:
            step_at = int(rng.integers(0, n))
            fz[step_at:] -= rng.uniform(2.0, 12.0)
        sc = StreamingContact(rule)
        hits = [i for i, v in enumerate(fz.astype(np.float64)) if sc.push(v)]
        expected = detect_contact(fz, rule)
        assert hits == ([expected] if expected >= 0 else [])
        assert sc.index == expected


def test_online_detector_is_a_bt_classifier(paper_net: dict[str, Any]) -> None:
    det = OnlineDetector(make_stepper(confident_scorer(paper_net, 0)), DecisionRule())
    assert isinstance(det, Classifier)
    assert det.last_output is None and det.push(np.zeros(6)) is None
    with pytest.raises(ValueError, match=r"\(6,\)"):
        det.push(np.zeros(5))
    with pytest.raises(ValueError, match="window"):
        OnlineDetector(make_stepper(confident_scorer(paper_net, 0)), DecisionRule(window=300))


def online_table(store: Store, ids: np.ndarray, scorer: TorchScorer, rule: DecisionRule) -> list:
    det = OnlineDetector(make_stepper(scorer), rule)
    out = []
    for aid in ids:
        det.run(store.ft[store.rows(int(aid))])
        out.append((det.decision or "", det.decision_index, det.decision_output))
    return out


def assert_online_equals_offline(
    store: Store, ids: np.ndarray, scorer: TorchScorer, rule: DecisionRule
) -> Any:
    offline = decide(store, ids, scorer, rule)
    online = online_table(store, ids, scorer, rule)
    assert [d for d, _, _ in online] == offline["decision"].tolist()
    assert [i for _, i, _ in online] == offline["decision_index"].tolist()
    for (_, _, p), (_, row) in zip(online, offline.iterrows(), strict=True):
        if p is not None:
            assert abs(p[0] - row["p_success"]) < 1e-5 and abs(p[1] - row["p_failure"]) < 1e-5
    return offline


@pytest.mark.parametrize(
    ("rule", "seed"),
    [
        (DecisionRule(threshold=0.6), 6),
        (DecisionRule(threshold=0.75, inclusive=True, start_offset_samples=40), 0),
        (DecisionRule(threshold=0.9, start="first_sample", start_offset_samples=100), 0),
    ],
)
def test_online_equals_offline_synthetic(
    synthetic_store: Store, paper_net: dict[str, Any], rule: DecisionRule, seed: int
) -> None:
    ids = np.arange(synthetic_store.n_attempts)
    offline = assert_online_equals_offline(
        synthetic_store, ids, confident_scorer(paper_net, seed), rule
    )
    codes = offline["code"].to_numpy()
    assert (codes != 0).any() and (codes == 0).any()  # real decisions, and some none


@pytest.mark.realdata
@pytest.mark.slow
def test_online_equals_offline_real(real_store: Store, paper_net: dict[str, Any]) -> None:
    reactive = real_store.ids("reactive")
    preemptive = real_store.ids("preemptive")
    # both experiments; the shortest and longest attempts; an attempt without contact
    no_contact = real_store.attempts.index[~real_store.attempts["contact_found"]].to_numpy()
    n = real_store.attempts["n_samples"]
    ids = np.unique(
        np.concatenate(
            [
                reactive[::30],
                preemptive[::45],
                [n.loc[reactive].idxmin(), n.loc[reactive].idxmax()],
                no_contact,
            ]
        )
    )
    codes = []
    for seed in (0, 4):
        offline = assert_online_equals_offline(
            real_store, ids, confident_scorer(paper_net, seed), DecisionRule()
        )
        codes += offline["code"].tolist()
        steps = (offline["decision_index"] - offline["start_index"])[offline["code"] != 0]
        assert steps.nunique() > 1  # decisions at varying steps, not all at the first window
    assert set(codes) == {-1, 0, 1}


def test_online_detector_drives_the_behaviour_tree(paper_net: dict[str, Any]) -> None:
    """In the Preemptive BT on the fake robot: the tree records what the detector decided,
    and its log's detector column is the detector's output."""
    from preempt.bt import FakeRobot, run_attempt

    scorer = confident_scorer({**paper_net, "window": 60}, seed=3)  # decides Neg at 265
    rule = DecisionRule(threshold=0.6, window=60, start="first_sample")
    outcomes = []
    for policy in ("reactive", "preemptive"):
        det = OnlineDetector(make_stepper(scorer), rule)
        record = run_attempt(FakeRobot(seat_after_twists=None), det, policy=policy)
        n = record.samples["t"].shape[0]
        assert n == det.n_pushed  # one push per tick
        assert record.decision == det.decision
        p = record.samples["detector"]
        assert np.isnan(p[:59]).all() and not np.isnan(p[59:]).any()
        if det.decision is not None:
            assert record.decision_time == pytest.approx(record.samples["t"][det.decision_index])
        if policy == "preemptive" and det.decision == "Neg":
            assert record.outcome == "preempted" and n == det.decision_index + 1
        outcomes.append((record.outcome, det.decision))
    assert outcomes == [("failure", "Neg"), ("preempted", "Neg")]
