"""Calibration on out-of-fold traces: the fitted maps, the scores, and the traces file."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from preempt.analysis import calibration, oof
from preempt.analysis.select import Traces


def _labels(rng: np.random.Generator, p_true: np.ndarray) -> np.ndarray:
    return (rng.random(p_true.shape) < p_true).astype(float)


def _traces(rng: np.random.Generator, n: int, scale: float = 3.0) -> Traces:
    """n attempts of 5-40 windows; a failure's windows score higher, over-confidently."""
    lengths = rng.integers(5, 40, n)
    success = rng.random(n) < 0.5
    z = np.concatenate(
        [rng.normal(-0.5 if s else 0.5, 1.0, k) for s, k in zip(success, lengths, strict=True)]
    )
    p = calibration.sigmoid(scale * z)
    return Traces(
        probs=np.column_stack([1 - p, p]),
        step_time_s=np.concatenate([np.arange(k) + 1.0 for k in lengths]),
        offsets=np.concatenate([[0], np.cumsum(lengths)]).astype(np.int64),
        success=success,
        duration_s=np.full(n, 30.0),
        attempt_ids=np.arange(n) * 2,
    )


def test_temperature_and_platt_recover_the_generating_map() -> None:
    rng = np.random.default_rng(0)
    z = rng.normal(0.0, 3.0, 40_000)
    raw = calibration.sigmoid(z)  # the model's P(failure): logit z
    y = _labels(rng, calibration.sigmoid(0.5 * z))  # truth: twice as far from 0.5 as it is
    temp = calibration.fit(raw, y, "temperature")
    assert temp.slope == pytest.approx(0.5, abs=0.03) and temp.intercept == 0.0
    y2 = _labels(rng, calibration.sigmoid(0.5 * z - 1.0))
    platt = calibration.fit(raw, y2, "platt")
    assert platt.slope == pytest.approx(0.5, abs=0.03)
    assert platt.intercept == pytest.approx(-1.0, abs=0.06)
    assert calibration.brier(platt.apply(raw), y2) < calibration.brier(raw, y2)


def test_isotonic_is_monotone_in_range_and_matches_sklearn() -> None:
    from sklearn.isotonic import IsotonicRegression

    rng = np.random.default_rng(1)
    raw = rng.random(3000)
    y = _labels(rng, raw**3)
    w = rng.random(3000) + 0.5
    cal = calibration.fit(raw, y, "isotonic", w)
    grid = np.linspace(-0.1, 1.1, 500)
    out = cal.apply(grid)
    assert np.all(np.diff(out) >= 0) and out.min() >= 0 and out.max() <= 1
    ref = IsotonicRegression(y_min=0, y_max=1, out_of_bounds="clip").fit(raw, y, sample_weight=w)
    np.testing.assert_allclose(cal.apply(raw), ref.predict(raw), atol=1e-12)
    assert calibration.ece(cal.apply(raw), y, w) < calibration.ece(raw, y, w)


def test_calibrators_keep_the_ranking_and_survive_json() -> None:
    rng = np.random.default_rng(2)
    raw = rng.random(500)
    y = _labels(rng, raw)
    for method in calibration.METHODS:
        cal = calibration.fit(raw, y, method)
        again = calibration.from_dict(json.loads(json.dumps(cal.as_dict())))
        np.testing.assert_array_equal(again.apply(raw), cal.apply(raw))
        order = np.argsort(raw)
        assert np.all(np.diff(cal.apply(raw)[order]) >= -1e-15), method
    np.testing.assert_array_equal(calibration.fit(raw, y, "identity").apply(raw), raw)
    with pytest.raises(ValueError, match="one of"):
        calibration.fit(raw, y, "beta")
    with pytest.raises(ValueError, match="one of"):
        calibration.from_dict({"method": "beta"})


def test_scores_of_known_cases() -> None:
    p, y = np.array([0.2, 0.8]), np.array([0.0, 1.0])
    assert calibration.brier(p, y) == pytest.approx(0.04)
    assert calibration.ece(p, y, bins=10) == pytest.approx(0.2)  # both bins off by 0.2
    assert calibration.log_loss(p, y) == pytest.approx(-np.log(0.8))
    # perfectly calibrated: P = 0.25 and a quarter fail
    assert calibration.ece(np.full(4, 0.25), np.array([1.0, 0, 0, 0])) == pytest.approx(0.0)
    r = calibration.reliability(np.array([0.0, 0.05, 1.0]), np.array([0.0, 1.0, 1.0]), bins=4)
    assert r["edges"] == [0.0, 0.25, 0.5, 0.75, 1.0]
    assert r["weight"] == pytest.approx([2 / 3, 0, 0, 1 / 3])  # P = 1 is in the last bin
    assert r["mean_p"][1] is None and r["observed"][0] == pytest.approx(0.5)
    with pytest.raises(ValueError, match="weight"):
        calibration.brier(p, y, np.array([0.0, 0.0]))


def test_attempt_weighting_gives_each_attempt_weight_one() -> None:
    tr = _traces(np.random.default_rng(3), 12)
    y, w = calibration.window_labels(tr, "attempt")
    owner = np.repeat(np.arange(tr.n), tr.lengths)
    np.testing.assert_allclose(np.bincount(owner, weights=w), 1.0)
    np.testing.assert_array_equal(y, (~tr.success[owner]).astype(float))
    assert calibration.window_labels(tr, "window")[1].sum() == tr.probs.shape[0]
    mean, labels = calibration.attempt_scores(tr, tr.probs[:, 1])
    assert mean[0] == pytest.approx(tr.probs[: tr.offsets[1], 1].mean())
    assert labels.shape == (12,)


def test_cross_calibration_never_uses_a_folds_own_labels() -> None:
    """Flipping the outcomes of fold 0's attempts changes every other fold's calibrated
    values (they are fitted on fold 0) but none of fold 0's own."""
    rng = np.random.default_rng(4)
    tr = _traces(rng, 60)
    fold = np.arange(60) % 3
    base = calibration.cross_calibrate(tr, fold, "platt")
    flipped = Traces(**{**tr.__dict__, "success": np.where(fold == 0, ~tr.success, tr.success)})
    other = calibration.cross_calibrate(flipped, fold, "platt")
    on_0 = np.repeat(fold == 0, tr.lengths)
    np.testing.assert_array_equal(base[on_0], other[on_0])
    assert not np.allclose(base[~on_0], other[~on_0])


def test_calibration_improves_out_of_fold_scores_of_an_overconfident_model() -> None:
    rng = np.random.default_rng(5)
    tr = _traces(rng, 200, scale=4.0)
    fold = np.arange(200) % 5
    raw = calibration.scores(tr, tr.probs[:, 1])
    for method in ("temperature", "platt", "isotonic"):
        cal = calibration.scores(tr, calibration.cross_calibrate(tr, fold, method))
        assert cal["window"]["brier"] < raw["window"]["brier"], method
        assert cal["window"]["ece"] < raw["window"]["ece"], method
    y, w = calibration.window_labels(tr)
    fitted = calibration.fit(tr.probs[:, 1], y, "temperature", w)
    out = calibration.calibrated_traces(tr, fitted)
    np.testing.assert_allclose(out.probs.sum(axis=1), 1.0)
    assert out.offsets is tr.offsets and fitted.slope < 0.5  # over-confident: T > 2


def test_out_of_fold_file_round_trips_and_is_reproducible(tmp_path: Path) -> None:
    tr = _traces(np.random.default_rng(6), 9)
    parts = [tr.subset(np.array([0, 1, 2])), tr.subset(np.arange(3, 9))]
    joined = oof.concat(parts)
    np.testing.assert_array_equal(joined.probs, tr.probs)
    data = oof.OutOfFold(traces=tr, fold=np.arange(9) % 3, header={"model": "m", "folds": 3})
    oof.save(tmp_path / "a.npz", data)
    oof.save(tmp_path / "b.npz", data)
    assert (tmp_path / "a.npz").read_bytes() == (tmp_path / "b.npz").read_bytes()
    back = oof.load(tmp_path / "a.npz")
    for name in oof.TRACE_ARRAYS:
        np.testing.assert_array_equal(getattr(back.traces, name), getattr(tr, name))
    np.testing.assert_array_equal(back.fold, data.fold)
    assert back.header["model"] == "m" and back.header["format"] == oof.FORMAT
    (tmp_path / "bad.npz").write_bytes(b"not a zip")
    with pytest.raises(ValueError, match="not an out-of-fold traces file"):
        oof.load(tmp_path / "bad.npz")
    with pytest.raises(ValueError, match="one fold per attempt"):
        oof.OutOfFold(traces=tr, fold=np.zeros(3, dtype=np.int64), header={})
