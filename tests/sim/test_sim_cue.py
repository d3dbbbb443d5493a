"""preempt.sim.cue: per-attempt features, their AUC and the median profile after contact."""

from __future__ import annotations

import numpy as np
import pytest

from preempt.sim.cue import attempt_features, feature_auc, main, median_profile


def _traces(n: int = 12, seed: int = 0) -> list[tuple[np.ndarray, int, bool]]:
    rng = np.random.default_rng(seed)
    out = []
    for k in range(n):
        failure = k % 2 == 0
        ft = rng.normal(0.0, 0.3, (1200, 6))
        ft[200:, 2] += -15.0 if failure else -1.0  # a failure keeps pressing
        out.append((ft, 200, failure))
    return out


def test_a_pressing_failure_is_the_top_cue() -> None:
    table = feature_auc(attempt_features(_traces()))
    fz = table.set_index("feature").loc["F_z_mean_0"]
    assert fz["auc_failure"] == 0.0  # every failure's F_z is below every success's
    assert fz["failure_median"] == pytest.approx(-15.0, abs=0.2)
    assert table.iloc[0]["feature"].startswith("F_z")
    # a channel without a difference has an AUC away from 0 and 1
    fx = table.set_index("feature").loc["F_x_mean_0", "auc_failure"]
    assert 0.1 < fx < 0.9


def test_profile_starts_at_contact() -> None:
    prof = median_profile(_traces(), bins=8)
    assert len(prof) == 8
    np.testing.assert_allclose(prof["failure_F_z"], -15.0, atol=0.3)
    np.testing.assert_allclose(prof["success_F_z"], -1.0, atol=0.3)
    # bins are 25 samples of the simulated sensor's 0.02 s period: 0.5 s apart
    np.testing.assert_allclose(np.diff(prof["t_s"]), 0.5)
    slower = median_profile(_traces(), bins=8, sample_period_s=0.04)
    np.testing.assert_allclose(np.diff(slower["t_s"]), 1.0)


def test_needs_a_source() -> None:
    with pytest.raises(SystemExit):
        main([])
