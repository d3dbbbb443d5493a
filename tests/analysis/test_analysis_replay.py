"""Counterfactual replay, bounds and Eq. 1 with the authors' detector, on hand-made attempts
whose answers are known analytically."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pytest
from builders import real_detect_store

from preempt.analysis import bounds, replay
from preempt.data.episodes import group_episodes
from preempt.data.store import Store
from preempt.detect.confusion import durations
from preempt.detect.recorded import reconstruct
from preempt.detect.rule import NEG, NONE, POS, DecisionRule
from preempt.figures import model_vs_experiment as fig
from preempt.figures.style import FigureInputError, Style
from preempt.makespan.formulas import preemptive_array

CFG = {"episodes": 4000, "replicates": 60, "confidence": 0.95}


@pytest.fixture(scope="module")
def real_store(mirror: Path, tmp_path_factory: pytest.TempPathFactory) -> Store:
    """The reactive and preemptive experiments of the real data, from the mirror."""
    return real_detect_store(mirror, tmp_path_factory.mktemp("real_detect"))


def episodes_frame(
    spec: list[list[tuple[bool, int, float, float]]], window_end_s: float = 7.0
) -> pd.DataFrame:
    """Attempts from [[(success, code, decision_time_s, duration_s), ...] per episode]."""
    rows = []
    for e, episode in enumerate(spec):
        for success, code, t, dur in episode:
            rows.append(
                {
                    "attempt_id": len(rows),
                    "episode": e,
                    "success": success,
                    "code": code,
                    "decision_time_s": t if code != NONE else np.nan,
                    "duration_s": dur,
                    "first_window_end_s": window_end_s if dur >= window_end_s else np.nan,
                }
            )
    return pd.DataFrame(rows)


def random_reactive(rng: np.random.Generator, n_episodes: int = 40) -> pd.DataFrame:
    """Reactive-like episodes (geometric failures, then one success) with a noisy detector
    that decides no earlier than the first window (7 s)."""
    spec = []
    for _ in range(n_episodes):
        episode = []
        for _ in range(rng.geometric(0.5) - 1):
            dur = rng.uniform(20.0, 90.0)
            code = rng.choice([NEG, POS, NONE], p=[0.8, 0.1, 0.1])
            episode.append((False, int(code), rng.uniform(7.0, dur), dur))
        dur = rng.uniform(10.0, 60.0)
        code = rng.choice([NEG, POS, NONE], p=[0.2, 0.5, 0.3])
        episode.append((True, int(code), rng.uniform(7.0, dur), dur))
        spec.append(episode)
    return episodes_frame(spec)


def perfect(frame: pd.DataFrame) -> pd.DataFrame:
    """The oracle as a detector: Neg at the first window's end on failures, Pos on successes."""
    s = frame["success"].to_numpy(bool)
    return frame.assign(
        code=np.where(s, POS, NEG), decision_time_s=frame["first_window_end_s"].to_numpy()
    )


def versus(held: pd.DataFrame, recorded: pd.DataFrame | None = None, seed: int = 0) -> Any:
    recorded = held if recorded is None else recorded
    return bounds.model_vs_experiment(held, recorded, {"preemptive_s": 80.0}, CFG, seed)


def test_a_detector_that_never_decides_replays_the_reactive_episodes() -> None:
    frame = random_reactive(np.random.default_rng(1)).assign(code=NONE, decision_time_s=np.nan)
    a = replay.from_frame(frame)
    measured = frame.groupby("episode")["duration_s"].sum().to_numpy()
    assert replay.expected_structure(a) == pytest.approx(measured.mean())
    sample = replay.simulate_structure(a, 500, np.random.default_rng(0))
    # no success is cut, so no tail: every replayed episode is a recorded one
    assert np.abs(sample[:, None] - measured[None, :]).min(axis=1).max() < 1e-9
    out = versus(frame)
    assert out["bounds"]["ours_paper_rule_s"] == pytest.approx(out["bounds"]["reactive_s"])
    assert out["eq9"]["derived_step0_s"]["value"] == pytest.approx(measured.mean())


def test_a_perfect_detector_replays_the_oracle() -> None:
    frame = perfect(random_reactive(np.random.default_rng(2)))
    out = versus(frame)
    assert out["replay"]["cut_successes"] == 0
    assert out["bounds"]["ours_paper_rule_s"] == pytest.approx(out["bounds"]["oracle_s"])
    expected = (
        np.where(frame["success"], frame["duration_s"], frame["first_window_end_s"]).sum()
        / frame["success"].sum()
    )
    assert out["oracle"]["value"] == pytest.approx(expected)


def test_tails_follow_the_geometric_law() -> None:
    # pool: one attempt that ends the episode (10 s), one that does not (4 s): the
    # number of extra draws is geometric(1/2), so E = 10 + 4 * (1 - p) / p = 14 s
    rng = np.random.default_rng(0)
    t = replay.tails(200_000, np.array([10.0, 4.0]), np.array([True, False]), rng)
    assert t.mean() == pytest.approx(14.0, abs=0.05)
    assert np.mean(t == 10.0) == pytest.approx(0.5, abs=0.01)
    assert np.mean(t == 14.0) == pytest.approx(0.25, abs=0.01)
    assert np.isinf(replay.tails(3, np.array([1.0]), np.array([False]), rng)).all()


def test_a_cut_success_draws_attempts_from_the_pool() -> None:
    # episode 0: a failure cut at 8 s, then a success cut at 9 s (FN): needs a tail;
    # episode 1: a success that runs its 20 s. Pool costs 8, 9, 20; one of three ends.
    frame = episodes_frame(
        [[(False, NEG, 8.0, 50.0), (True, NEG, 9.0, 30.0)], [(True, POS, 5.0, 20.0)]]
    )
    a = replay.from_frame(frame)
    tail = (8.0 + 9.0 + 20.0) / 1  # renewal: sum of costs / ending attempts
    assert replay.expected_structure(a) == pytest.approx(((8 + 9 + tail) + 20.0) / 2)
    sample = replay.simulate_structure(a, 200_000, np.random.default_rng(0))
    assert sample.mean() == pytest.approx(replay.expected_structure(a), rel=0.01)
    assert sample.min() == pytest.approx(20.0)  # episode 1 as recorded
    assert (sample[sample != 20.0] >= 8 + 9 + 20.0).all()  # a tail ends with the 20 s one


def test_structure_and_resampled_share_the_exact_mean_equal_to_eq1_with_cell_means() -> None:
    frame = random_reactive(np.random.default_rng(3), n_episodes=60)
    a = replay.from_frame(frame)
    exact = replay.expected_structure(a)
    assert exact == pytest.approx(replay.expected_makespan(a.cost_s, a.ends))
    s, c = frame["success"].to_numpy(bool), frame["code"].to_numpy()
    dur, t = frame["duration_s"].to_numpy(), frame["decision_time_s"].to_numpy()
    n = len(frame)
    cell = {
        "tp": s & (c == POS),
        "fn": s & (c == NEG),
        "tn": ~s & (c == NEG),
        "fp": ~s & (c == POS),
        "ncs": s & (c == NONE),
        "ncf": ~s & (c == NONE),
    }
    p = {k: v.sum() / n for k, v in cell.items()}
    ending, running = cell["tp"] | cell["ncs"], cell["fp"] | cell["ncf"]
    eq1_cell_means = preemptive_array(
        *(p[k] for k in ("tp", "fn", "tn", "fp", "ncs", "ncf")),
        dur[ending].mean(),
        dur[running].mean(),
        t[c == NEG].mean(),
        step_s=0.0,
        apply_validity=False,
    )
    assert exact == pytest.approx(float(eq1_cell_means))
    out = versus(frame)
    for method in ("structure", "resampled"):
        r = out["replay"][method]
        assert r["ci_s"][0] < exact < r["ci_s"][1]
        assert r["mc_mean_s"] == pytest.approx(exact, rel=0.1)


def test_bounds_order_oracle_below_ours_below_reactive() -> None:
    for seed in range(5):
        frame = random_reactive(np.random.default_rng(10 + seed))
        b = versus(frame)["bounds"]
        assert b["oracle_s"] <= b["reactive_s"]
        assert b["oracle_step1_s"] == pytest.approx(
            b["oracle_s"] + len(frame) / frame["success"].sum()
        )
    # a good detector (Neg on 90 % of failures after the window, rare FN) lies between
    frame = random_reactive(np.random.default_rng(20), n_episodes=80)
    s = frame["success"].to_numpy(bool)
    rng = np.random.default_rng(21)
    good = np.where(s, np.where(rng.random(s.size) < 0.05, NEG, POS), NEG)
    good = np.where(~s & (rng.random(s.size) < 0.1), NONE, good)
    t = np.where(good == NONE, np.nan, rng.uniform(7.0, frame["duration_s"].to_numpy()))
    b = versus(frame.assign(code=good, decision_time_s=t))["bounds"]
    assert b["oracle_s"] < b["ours_paper_rule_s"] < b["reactive_s"]


def test_the_oracle_is_always_right_but_not_time_optimal() -> None:
    # one short success and one very long one, cut early (FN): retrying beats waiting,
    # so a wrong detector can beat the 'always right' oracle (why it is a bound only for
    # detectors that classify the outcome: docs/decisions/0020-*)
    frame = episodes_frame([[(True, POS, 7.0, 10.0)], [(True, NEG, 7.0, 1000.0)]])
    b = versus(frame)["bounds"]
    assert b["ours_paper_rule_s"] == pytest.approx((10.0 + 7.0) / 1)
    assert b["oracle_s"] == pytest.approx((10.0 + 1000.0) / 2)
    assert b["ours_paper_rule_s"] < b["oracle_s"]


def test_every_success_cut_is_an_infinite_makespan() -> None:
    frame = episodes_frame([[(False, NEG, 8.0, 50.0), (True, NEG, 9.0, 30.0)]])
    with pytest.raises(replay.InfiniteMakespanError):
        replay.from_frame(frame)


def test_bootstrap_is_deterministic_given_the_seed() -> None:
    frame = random_reactive(np.random.default_rng(4))
    a, b, c = versus(frame, seed=7), versus(frame, seed=7), versus(frame, seed=8)
    assert a == b
    assert a["replay"]["structure"]["ci_s"] != c["replay"]["structure"]["ci_s"]
    assert a["replay"]["structure"]["expected_s"] == c["replay"]["structure"]["expected_s"]


def test_order_by_episode_drops_trailing_failures_and_renumbers() -> None:
    frame = pd.DataFrame({"attempt_id": [5, 3, 4, 9], "x": [0, 1, 2, 3]})
    episode = pd.Series([1, 1, 3, -1], index=[3, 4, 5, 9])
    out = replay.order_by_episode(frame, episode)
    assert out["attempt_id"].tolist() == [3, 4, 5]
    assert out["episode"].tolist() == [0, 0, 1]
    with pytest.raises(ValueError, match="no episode"):
        replay.order_by_episode(frame, episode.drop(9))


def test_eq1_with_the_authors_statistics_on_a_synthetic_preemptive_set() -> None:
    # preempted attempts are labelled failures and end 0.1 s after their Neg
    spec = [
        [(False, NEG, 10.0, 10.1), (True, NONE, 0.0, 30.0)],
        [(False, POS, 12.0, 60.0), (False, NEG, 15.0, 15.1), (True, POS, 9.0, 25.0)],
        [(False, NONE, 0.0, 70.0), (True, POS, 8.0, 20.0)],
    ]
    frame = episodes_frame(spec)
    out = bounds.authors_eq1(frame, n_episodes=3)
    assert out["counts"] == {"tp": 2, "ncs": 1, "fp": 1, "ncf": 1, "neg": 2}
    assert out["mtn_s"] == pytest.approx(12.5)
    assert out["mts_s"] == pytest.approx(25.0)
    assert out["mtf_s"] == pytest.approx(65.0)  # failures that were not preempted
    # continuous: an identity up to the 0.1 s each preempted file runs on after its Neg
    measured = frame["duration_s"].sum() / 3
    assert out["measured_from_files_s"] == pytest.approx(measured)
    assert out["derived_step0_s"] == pytest.approx(measured - 2 * 0.1 / 3)
    assert out["post_decision_s_per_episode"] == pytest.approx(0.2 / 3)
    assert out["derived_step1_s"] == pytest.approx(out["derived_step0_s"] + 7 / 3)
    # printed: denominator P_TP + P_NCS + P_NCF instead of P_TP + P_NCS
    assert out["printed_s"] == pytest.approx(out["derived_step1_s"] * 3 / 4)
    # TN and FN cannot be told apart, and Eq. 1 does not need to
    for fn in (0.0, 1 / 7, 2 / 7):
        split = preemptive_array(
            2 / 7, fn, 2 / 7 - fn, 1 / 7, 1 / 7, 1 / 7, 25.0, 65.0, 12.5, apply_validity=False
        )
        assert float(split) == pytest.approx(out["derived_step1_s"])
    mve = versus(episodes_frame([[(True, POS, 8.0, 20.0)]] * 3), frame)
    lo, hi = mve["eq1_authors"]["ci_s"]["derived_step0_s"]
    assert lo <= out["derived_step0_s"] <= hi


def test_model_vs_experiment_figure(tmp_path: Path) -> None:
    from preempt.figures.print_size import measure_pdf

    held = random_reactive(np.random.default_rng(5))
    mve = versus(held)
    detect = {"bounds": mve.pop("bounds"), "model_vs_experiment": mve}
    rows = fig.entries(detect)
    assert [g for g, _ in fig.GROUPS] == list(dict.fromkeys(e.group for e in rows))
    identity = [e for e in rows if e.group == "identity"]
    # continuous Eq. 9 from the same attempts is the measured reactive mean, exactly
    assert identity[0].form == "continuous"
    assert identity[0].value == pytest.approx(mve["measured_reactive_from_attempts_s"])
    assert identity[0].error_pct == pytest.approx(0.0, abs=1e-9)
    ours = [e for e in rows if e.colour == "ours"]
    assert ours and all(e.group == "out_of_sample" and e.measured == 80.0 for e in ours)
    replayed = [e for e in rows if e.form == "replay"]
    assert replayed[0].value == mve["replay"]["structure"]["expected_s"]
    assert replayed[0].ci == tuple(mve["replay"]["structure"]["ci_s"])
    path = tmp_path / "d.json"
    path.write_text(json.dumps(detect))
    style = Style(formats=("png", "pdf"))
    written = fig.draw("fig_model_vs_experiment", {"detect": path}, tmp_path / "f", style, {})
    assert written["png"].stat().st_size > 10_000
    size = measure_pdf(written["pdf"])
    assert size.width_in <= 7.21 and size.min_font_pt >= 7.0
    with pytest.raises(FigureInputError, match="model_vs_experiment"):
        fig.entries({"bounds": {}})


def test_identities_on_the_real_data(real_store: Any) -> None:
    """No detector replays the measured reactive mean (101.56 s); Eq. 1 continuous with
    the authors' detector's own statistics reproduces the measured preemptive mean
    (83.40 s) up to the samples each preempted file runs on after its Neg."""
    ids = real_store.ids("reactive")
    eps = group_episodes(real_store.select("reactive"), "samples", 0.02)
    frame = pd.DataFrame(
        {
            "attempt_id": ids,
            "success": real_store.attempts["success"].to_numpy(bool)[ids],
            "code": NONE,
            "decision_time_s": np.nan,
            "duration_s": durations(real_store, ids, "samples", 0.02),
        }
    )
    a = replay.from_frame(replay.order_by_episode(frame, eps.attempt_episode))
    assert a.n_episodes == 120
    assert replay.expected_structure(a) == pytest.approx(eps.table["makespan_s"].mean())
    assert replay.expected_structure(a) == pytest.approx(101.557, abs=1e-3)

    pre = real_store.ids("preemptive")
    rec = reconstruct(real_store, pre, DecisionRule(), "samples", 0.02)
    rec_eps = group_episodes(real_store.select("preemptive"), "samples", 0.02)
    out = bounds.authors_eq1(replay.order_by_episode(rec, rec_eps.attempt_episode), 120)
    measured = rec_eps.table["makespan_s"].mean()
    assert measured == pytest.approx(83.4037, abs=1e-3)
    gap = measured - out["derived_step0_s"]
    assert gap == pytest.approx(out["post_decision_s_per_episode"])
    assert 0 <= gap < 0.05
    assert out["derived_step1_s"] == pytest.approx(out["derived_step0_s"] + 330 / 120)
