"""The real dataset, fetched from the mirror: counts the paper and the data agree on."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from preempt import config
from preempt.data.episodes import group_episodes
from preempt.data.fetch import Source, fetch
from preempt.data.preprocess import Settings, build_store
from preempt.data.store import Store
from preempt.data.validate import validate_paths
from preempt.data.windows import WindowIndex

pytestmark = [pytest.mark.realdata, pytest.mark.slow]


@pytest.fixture(scope="module")
def real(mirror: Path, tmp_path_factory: pytest.TempPathFactory, project_root: Path):
    params = config.load_params(project_root / "params.yaml")
    source = Source.from_params(params["data"]["source"])
    source = Source(**{**source.__dict__, "manifest": project_root / source.manifest})
    raw = tmp_path_factory.mktemp("real") / "raw"
    n_files = fetch(source, raw, mirror)
    store = build_store(raw, Settings.from_params(params["data"]))
    return raw, n_files, store, params


def test_fetch_from_mirror(real) -> None:
    raw, n_files, _, _ = real
    csvs = sorted(raw.rglob("*.csv"))
    assert len(csvs) == 821 and n_files == 823  # + LICENSE and README.md
    assert not (raw / ".gitignore").exists()
    n, problems = validate_paths([raw])
    assert n == 821 and problems == []


def test_counts(real) -> None:
    _, _, store, _ = real
    a = store.attempts
    counts = {k: (len(g), int(g["success"].sum())) for k, g in a.groupby("experiment")}
    assert counts == {"training": (250, 141), "reactive": (241, 120), "preemptive": (330, 120)}
    assert a.index.tolist() == list(range(821))
    assert (
        a["experiment"].tolist() == ["training"] * 250 + ["reactive"] * 241 + ["preemptive"] * 330
    )
    assert store.ft.shape == (int(a["n_samples"].sum()), 6)
    assert (a.groupby("experiment")["start_time"].apply(lambda s: s.is_monotonic_increasing)).all()


def test_episodes(real) -> None:
    _, _, store, params = real
    for key in ("reactive", "preemptive"):
        ep = group_episodes(store.select(key), "timestamps", params["data"]["sample_period_s"])
        assert len(ep.table) == 120 and ep.trailing == ()
        assert ep.table["n_attempts"].sum() == len(store.select(key))


def test_contact_agrees_with_the_robots_detector(real) -> None:
    """The live detector starts a fixed number of samples after the robot's contact."""
    _, _, store, _ = real
    a = store.attempts
    assert a["contact_found"].mean() > 0.99
    pre = store.select("preemptive")
    lag = (pre["detector_first_index"] - pre["contact_index"]).to_numpy()
    median = np.median(lag)
    assert 440 <= median <= 470
    assert np.mean(np.abs(lag - median) <= 5) > 0.9


def test_windows_and_round_trip(real, tmp_path: Path) -> None:
    _, _, store, _ = real
    index = WindowIndex.build(store, store.ids("training"), length=350, stride=50)
    assert len(index) > 1000
    assert index.gather(np.arange(8)).shape == (8, 350, 6)
    store.save(tmp_path / "store")
    back = Store.load(tmp_path / "store")
    assert back.attempts.equals(store.attempts) and np.array_equal(back.ft, store.ft)
