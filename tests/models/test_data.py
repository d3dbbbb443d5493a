"""The window data: trimmed at contact, split by attempt, every window once per epoch."""

from __future__ import annotations

import numpy as np
import pytest

from preempt.data.store import Store
from preempt.training.data import (
    TrainSteps,
    WindowDataModule,
    attempt_set,
    split,
    window_starts,
)

from .conftest import tiny_store


def test_attempt_set_trims_at_contact_and_keeps_training_only(store: Store) -> None:
    att = attempt_set(store, "training", 350)
    training = store.attempts[store.attempts["experiment"] == "training"]
    assert len(att) == len(training)
    np.testing.assert_array_equal(att.lengths, training["n_samples"] - training["contact_index"])
    first = int(training.index[0])
    begin = store.offsets[first] + int(training["contact_index"].iloc[0])
    np.testing.assert_array_equal(att.ft[: att.lengths[0]], store.ft[begin : store.offsets[1]])
    np.testing.assert_array_equal(att.failure, (~training["success"].to_numpy()).astype(int))


def test_too_short_attempts_are_dropped_and_missing_columns_named() -> None:
    short = tiny_store({"training": 4}, min_len=300)
    with pytest.raises(ValueError, match="no attempts of experiment 'training'"):
        attempt_set(tiny_store({"reactive": 2}), "training", 350)
    after_contact = short.attempts["n_samples"] - short.attempts["contact_index"]
    assert len(attempt_set(short, "training", 250)) == 4
    assert len(attempt_set(short, "training", 300)) == int((after_contact >= 300).sum())
    with pytest.raises(ValueError, match="no 'training' attempt has a full window of 400"):
        attempt_set(short, "training", 400)
    no_contact = tiny_store({"training": 3})
    no_contact.attempts.loc[1, "contact_index"] = -1
    kept = attempt_set(no_contact, "training", 350)
    assert kept.attempt_ids.tolist() == [0, 2]
    bad = tiny_store({"training": 2})
    object.__setattr__(bad, "attempts", bad.attempts.drop(columns="contact_index"))
    with pytest.raises(ValueError, match="contact_index"):
        attempt_set(bad, "training", 350)


def test_split_is_seeded_disjoint_and_stratified() -> None:
    att = attempt_set(tiny_store({"training": 40}), "training", 350)
    train, val = split(att, 0.25, seed=3)
    assert set(train).isdisjoint(val) and len(train) + len(val) == len(att)
    assert att.failure[val].sum() == 5 and (1 - att.failure[val]).sum() == 5
    again = split(att, 0.25, seed=3)
    np.testing.assert_array_equal(val, again[1])
    assert not np.array_equal(val, split(att, 0.25, seed=4)[1])


def test_window_starts_lie_inside_their_attempt() -> None:
    att = attempt_set(tiny_store({"training": 6}), "training", 350)
    for stride in (1, 7):
        starts, owner = window_starts(att, 350, stride)
        assert len(starts) == att.n_windows(350, stride).sum()
        assert (starts >= att.offsets[owner]).all()
        assert (starts + 350 <= att.offsets[owner + 1]).all()


@pytest.mark.parametrize(
    ("sampling", "segment"), [("stream", None), ("windows", None), ("stream", 800)]
)
def test_an_epoch_sees_every_window_once(sampling: str, segment: int | None) -> None:
    att = attempt_set(tiny_store({"training": 10}), "training", 350)
    steps = TrainSteps(att, 350, 1, sampling, 3, 64, seed=0, epoch=0, segment=segment)
    seen = []
    shapes = set()
    for i in range(len(steps)):
        item = steps[i]
        shapes.add(tuple(item["x"].shape))
        if segment is None:
            group, _ = steps.steps[i]
            sub, lo = att.subset(group), 0
        else:
            sub, lo = steps.stream, steps.segments[i][0] * steps.hop
        if sampling == "windows":
            assert len(item["starts"]) <= 64
        # map the step's starts back to (attempt id, start within the attempt)
        pos = item["starts"].numpy() + lo
        owner = np.searchsorted(sub.offsets, pos, side="right") - 1
        assert (pos + 350 <= sub.offsets[owner + 1]).all()  # never straddles attempts
        x = item["x"].numpy()
        np.testing.assert_array_equal(x[:, item["starts"][0] :][:, :350], sub.ft[pos[0] :][:350].T)
        assert (item["y"].numpy() == sub.failure[owner]).all()
        seen += list(zip(sub.attempt_ids[owner], pos - sub.offsets[owner], strict=True))
    assert len(seen) == len(set(seen)) == att.n_windows(350).sum()
    if segment is not None:
        assert shapes == {(6, segment)}  # one input shape for every step
    other = TrainSteps(att, 350, 1, sampling, 3, 64, seed=0, epoch=1, segment=segment)
    assert [other[i]["y"].tolist() for i in range(len(other))] != [
        steps[i]["y"].tolist() for i in range(len(steps))
    ]


def test_datamodule_subset_is_balanced(store: Store) -> None:
    dm = WindowDataModule(store, max_attempts=8, val_fraction=0.25, seed=0)
    summary = dm.summary()
    assert summary["train_attempts"] + summary["val_attempts"] == 8
    assert summary["train_failures"] + summary["val_failures"] == 4
    assert set(dm.train_set.attempt_ids).isdisjoint(dm.val_set.attempt_ids)
