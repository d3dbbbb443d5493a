"""MiniRocket's safe persistence: save/load gives the fitted estimator's scores."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from preempt.detect.scorer import ModelFileError, PeriodicScorer, RocketScorer, load_scorer
from preempt.models.rocket import MiniRocketWindows, RocketFileError


@pytest.fixture(scope="module")
def data() -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(0)
    x = rng.normal(size=(40, 6, 60)).cumsum(-1)
    y = (np.arange(40) % 2).astype(int)
    x[y == 1, 5] += np.sin(np.arange(60) / 3.0)
    return x, y


@pytest.fixture(scope="module")
def fitted(data: tuple[np.ndarray, np.ndarray]) -> MiniRocketWindows:
    x, y = data
    return MiniRocketWindows(in_channels=6, window=60, n_kernels=168, seed=1).fit(x, y)


def test_scores_equal_aeons_pipeline(fitted: MiniRocketWindows, data: tuple) -> None:
    x, _ = data
    aeon_decision = fitted._clf.pipeline_.decision_function(x)
    np.testing.assert_allclose(fitted.decision_function(x), aeon_decision, rtol=1e-5, atol=1e-5)
    p = fitted.predict_proba(x)
    np.testing.assert_allclose(p.sum(axis=1), 1.0)
    assert ((p[:, 1] > 0.5) == (fitted._clf.predict(x) == 1)).all()


def test_save_load_round_trip(fitted: MiniRocketWindows, data: tuple, tmp_path: Path) -> None:
    x, _ = data
    path = fitted.save(tmp_path / "model.npz", extra={"model": {"name": "minirocket"}})
    loaded, header = MiniRocketWindows.load(path)
    assert header["extra"]["model"]["name"] == "minirocket"
    np.testing.assert_array_equal(loaded.predict_proba(x), fitted.predict_proba(x))
    with np.load(path, allow_pickle=False) as z:  # nothing in the file needs pickle
        assert all(z[k].dtype != object for k in z.files)


def test_load_scorer_reads_a_rocket_export(fitted: MiniRocketWindows, tmp_path: Path) -> None:
    fitted.save(tmp_path / "model.npz", extra={"model": {"name": "minirocket"}})
    scorer = load_scorer(tmp_path / "model.pt")  # the detect stage's path: falls back to .npz
    assert isinstance(scorer, RocketScorer)
    ft = np.random.default_rng(3).normal(size=(100, 6)).cumsum(0)
    stream = scorer.stream_probs(ft)
    windows = np.stack([ft[k : k + 60].T for k in range(41)])
    np.testing.assert_allclose(stream, fitted.predict_proba(windows), rtol=1e-12)
    periodic = load_scorer(tmp_path, decision_period=10)
    assert isinstance(periodic, PeriodicScorer) and periodic.decision_period == 10


def test_load_refuses_other_files(tmp_path: Path) -> None:
    bad = tmp_path / "model.npz"
    np.savez(bad, header=np.asarray('{"format": "something-else"}'))
    with pytest.raises(RocketFileError):
        MiniRocketWindows.load(bad)
    pickled = tmp_path / "pickled.npz"
    np.savez(pickled, header=np.array([{"a": 1}], dtype=object))
    with pytest.raises(ModelFileError):
        load_scorer(pickled)


def test_periodic_scorer_holds_every_kth_output() -> None:
    class Counting:
        window, in_channels = 5, 1

        def window_probs(self, w: np.ndarray) -> np.ndarray:
            first = w[:, 0, 0]
            return np.stack([first / 100, 1 - first / 100], axis=1)

        def stream_probs(self, ft: np.ndarray) -> np.ndarray:
            raise AssertionError("not used for period > 1")

    ft = np.arange(30, dtype=float)[:, None]
    probs = PeriodicScorer(Counting(), 4).stream_probs(ft)
    assert probs.shape == (26, 2)
    np.testing.assert_allclose(probs[:, 0] * 100, (np.arange(26) // 4) * 4)
