"""Stage collect (workers, shards, manifest, the real loader) and the closed loop, tiny sizes."""

from __future__ import annotations

import json
import logging
import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from omegaconf import OmegaConf

from preempt.bt.fake import ScriptedClassifier
from preempt.bt.runner import run_attempt
from preempt.cli import main
from preempt.config import load_params
from preempt.data.contact import ContactRule
from preempt.data.preprocess import Settings, build_store
from preempt.data.validate import validate_paths
from preempt.errors import UserError
from preempt.figures.sim_closed_loop import make
from preempt.figures.style import Style
from preempt.figures.uncertainty import Bootstrap
from preempt.report import sim_closed_loop
from preempt.sim.collect import (
    collection_plan,
    load_shards,
    plan_units,
    run_units,
    save_shard,
    unit_seed,
)
from preempt.sim.config import SimConfig, SkillConfig
from preempt.sim.robot import SimRobot
from preempt.stages.collect import plan_text, run_shard, shards_main

CFG = SimConfig()
#: the pre-tuning speeds: 6-13 s attempts, for tests of the machinery (not of the timing)
FAST_SKILL = {
    "descend_speed": 0.005,
    "contact_force": 5.0,
    "overshoot": 0.002,
    "twist_speed": math.radians(30.0),
    "lift_speed": 0.005,
    "push_speed": 0.005,
}
FAST = replace(CFG, skill=replace(CFG.skill, **FAST_SKILL))


def _params(tmp_path: Path, **collect: int) -> Path:
    params = load_params()
    params["sim"]["skill"].update(FAST_SKILL)
    params["sim"]["collect"].update({"workers": 1, **collect})
    path = tmp_path / "params.yaml"
    path.write_text(yaml.safe_dump(params))
    return path


def test_tree_timing_and_force_are_of_the_real_order() -> None:
    # a 3 mm offset fails all 6 iterations: the real failures last 67.8-69.0 s (MTF 68.4 s)
    robot = SimRobot(CFG, hole_offset=(0.003, 0.0))
    record = run_attempt(robot, ScriptedClassifier(at=None), CFG.skill.tree_params(), "reactive")
    assert record.outcome == "failure" and record.iterations == 6
    assert 64.0 <= record.duration_s <= 72.0
    assert record.contact_time is not None and 5.5 <= record.contact_time <= 7.5  # real 6.5 s
    fz = record.frame()["F_z"].to_numpy()
    pressing = fz[np.abs(fz) > 3.0]
    assert -12.0 <= float(np.median(pressing)) <= -7.0  # real median -8.8 N


def test_tree_params_mirror_the_skill() -> None:
    p = SkillConfig().tree_params()
    assert p.twist_speed == SkillConfig.twist_speed and p.contact_force == 10.0
    assert p.hole.z == 0.0 and p.iterations == 6


def test_unit_seeds_are_independent_of_order_and_distinct() -> None:
    seeds = {
        unit_seed(0, e, u, a) for e in ("training", "reactive") for u in range(20) for a in (0, 1)
    }
    assert len(seeds) == 80
    assert unit_seed(3, "reactive", 5, 1) == unit_seed(3, "reactive", 5, 1)
    assert unit_seed(3, "reactive", 5, 1) != unit_seed(4, "reactive", 5, 1)


def test_attempts_alone_keeps_the_configured_episodes() -> None:
    """Issue 16: `--attempts N` overrides only the training attempts, as its help says."""
    reactive, preemptive = CFG.collect.reactive_episodes, CFG.closed_loop.preemptive_episodes
    assert reactive > 0 and preemptive > 0
    assert collection_plan(CFG, attempts=20) == {
        "training": (20, "reactive", False),
        "reactive": (reactive, "reactive", True),
    }
    plan = collection_plan(CFG, attempts=0, policy="preemptive")
    assert plan == {"preemptive": (preemptive, "preemptive", True)}
    assert plan_text(plan) == f"preemptive {preemptive} episodes (preemptive)"
    assert collection_plan(CFG, attempts=20, episodes=0) == {"training": (20, "reactive", False)}


def test_nothing_to_simulate_is_a_user_error(tmp_path: Path, caplog) -> None:
    argv = ["collect", "--out", str(tmp_path / "x"), "--params", str(_params(tmp_path))]
    assert main([*argv, "--attempts", "0", "--episodes", "0"]) == 2
    assert "collect: nothing to simulate" in caplog.text
    assert not (tmp_path / "x").exists()


def test_shard_app_without_its_keys_is_a_user_error() -> None:
    job = OmegaConf.create(load_params())
    with pytest.raises(UserError, match=r"give \+shard= \(\+shard=K"):
        shards_main.__wrapped__(job)


@pytest.mark.slow  # over ~7 s: make test runs it, make check does not
def test_workers_and_shards_give_the_same_attempts(tmp_path: Path) -> None:
    cfg = replace(FAST, lateral_sd=0.0015)
    units = plan_units({"training": (3, "reactive", False), "reactive": (2, "reactive", True)})
    one = run_units(cfg, units, 7, workers=1, progress=False)
    two = run_units(cfg, units, 7, workers=2, progress=False)
    shards = []
    for k in range(2):
        path = tmp_path / f"shard-{k}.parquet"
        save_shard(run_units(cfg, units[k::2], 7, workers=1, progress=False), path)
        shards.append(path)
    merged = load_shards(shards[::-1])  # file order must not matter
    for other in (two, merged):
        assert [[a.seed for a in r] for r in other] == [[a.seed for a in r] for r in one]
        for r1, r2 in zip(one, other, strict=True):
            for a, b in zip(r1, r2, strict=True):
                assert (a.outcome, a.label, a.offset) == (b.outcome, b.label, b.offset)
                np.testing.assert_array_equal(
                    a.frame[["F_x", "F_z", "T_z"]].to_numpy(),
                    b.frame[["F_x", "F_z", "T_z"]].to_numpy(),
                )
    with pytest.raises(ValueError, match="more than once"):
        load_shards([shards[0], shards[0]])


def test_collect_stage_layout_manifest_and_real_loader(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    params = _params(tmp_path, training_attempts=3, reactive_episodes=2)
    out, summary = tmp_path / "raw", tmp_path / "collect.json"
    argv = ["collect", "--out", str(out), "--params", str(params)]
    caplog.set_level(logging.INFO)
    assert main([*argv, "--summary", str(summary)]) == 0
    # the plan first, and (stderr not a terminal, as under dvc repro) progress as log lines
    plan = "training 3 attempts (reactive), reactive 2 episodes (reactive)"
    assert f"collect plan: {plan}; 1 worker(s), seed 0" in caplog.messages
    assert any(m.startswith("collect: 5 units in ") for m in caplog.messages)
    manifest = json.loads((out / "collect.json").read_text())
    files = sorted(p.relative_to(out).as_posix() for p in out.rglob("*.csv"))
    assert files == sorted(r["file"] for r in manifest["attempts"])
    assert {f.split("/")[0] for f in files} == {"Twist-Training", "Twist-Reactive-Verification"}
    assert manifest["summary"]["training"]["attempts"] == 3
    assert manifest["summary"]["reactive"]["episodes"] == 2
    assert json.loads(summary.read_text())["training"]["attempts"] == 3
    checked, problems = validate_paths(
        [out / "Twist-Training", out / "Twist-Reactive-Verification"]
    )
    assert checked == len(files) and problems == []

    # the real preprocessing reads the simulated attempts back
    data = load_params()["data"]
    settings = Settings.from_params(
        {**data, "experiments": {k: data["experiments"][k] for k in ("training", "reactive")}}
    )
    store = build_store(out, settings)
    rows = {r["file"]: r for r in manifest["attempts"]}
    for _, info in store.attempts.iterrows():
        row = rows[info["file"]]
        assert info["n_samples"] == row["n_samples"]
        assert bool(info["success"]) == (row["label"] == 1)
        assert info["contact_found"]
    # episodes end at their first success, as the verification experiments do
    reactive = store.select("reactive").sort_values("start_time")
    assert reactive["success"].sum() == 2 and bool(reactive["success"].iloc[-1])

    # the merge of shards writes the same bytes as the one-process run
    p = load_params(params)
    shard_files = [run_shard(p, k, 2, tmp_path / "shards") for k in range(2)]
    merged = tmp_path / "merged"
    argv = ["collect", "--merge", *map(str, shard_files), "--out", str(merged)]
    assert main([*argv, "--params", str(params)]) == 0
    for name in files:
        assert (merged / name).read_bytes() == (out / name).read_bytes()


@pytest.mark.slow  # over ~7 s: make test runs it, make check does not
def test_closed_loop_on_a_tiny_config(tmp_path: Path) -> None:
    params_path = _params(tmp_path, training_attempts=6, reactive_episodes=0)
    params = load_params(params_path)
    params["sim"]["closed_loop"].update(
        max_epochs=1, reactive_episodes=2, preemptive_episodes=2, workers=1
    )
    params["sim"]["closed_loop"]["train"]["trainer"]["limit_train_batches"] = 2
    params_path.write_text(yaml.safe_dump(params))
    raw = tmp_path / "raw"
    argv = ["collect", "--out", str(raw), "--params", str(params_path), "--no-progress"]
    assert main(argv) == 0
    out = tmp_path / "cl.json"
    episodes = tmp_path / "episodes.csv"
    argv = [
        "sim_closed_loop",
        "--raw",
        str(raw),
        "--model-dir",
        str(tmp_path / "model"),
        "--out",
        str(out),
        "--episodes",
        str(episodes),
        "--attempts",
        str(tmp_path / "attempts.csv"),
        "--preemptive-raw",
        str(tmp_path / "closed_loop_raw"),
        "--params",
        str(params_path),
        "--timings",
        str(tmp_path / "timings.json"),
        "--no-progress",
    ]
    assert main(argv) == 0
    assert (tmp_path / "model" / "model.pt").is_file()
    metrics = json.loads(out.read_text())
    assert "wall" not in out.read_text()  # the seconds are the timings record's
    assert json.loads((tmp_path / "timings.json").read_text())["seconds"]["episodes"] > 0
    assert metrics["reactive"]["episodes"] == 2 and metrics["preemptive"]["episodes"] == 2
    conf = metrics["reactive"]["confusion"]
    assert sum(conf["counts"].values()) == conf["attempts"] >= 2
    table = pd.read_csv(episodes)
    assert list(table["policy"]) == ["reactive"] * 2 + ["preemptive"] * 2
    assert table["succeeded"].all() and (table["makespan_s"] > 0).all()
    rows = {r.id: r for r in sim_closed_loop.fragment({"sim_closed_loop": metrics}, params).rows}
    assert rows["sim_reactive_makespan_s"].reproduced == pytest.approx(
        table.loc[table.policy == "reactive", "makespan_s"].mean()
    )
    assert all(isinstance(r.reproduced, float) for r in rows.values())
    per_attempt = pd.read_csv(tmp_path / "attempts.csv")
    assert len(per_attempt) == table["attempts"].sum()
    assert set(per_attempt["outcome"]) <= {"success", "failure", "preempted"}
    peaks = metrics["reactive"]["peak_p_failure"]
    n_reactive = (per_attempt["policy"] == "reactive").sum()
    assert peaks["failures"]["attempts"] + peaks["successes"]["attempts"] == n_reactive

    boot = Bootstrap.from_params(params)
    written = make(table, metrics, tmp_path / "fig", Style(), per_attempt, 0.9, boot)
    assert written["png"].stat().st_size > 10_000

    # the closed loop wrote its preemptive episodes in the dataset's layout; `collect
    # --policy preemptive` with the same detector, seed and count writes the same bytes,
    # and preprocess reads them beside collect's folders
    pre = tmp_path / "preemptive_raw"
    seed = str(params["sim"]["closed_loop"]["seed"])
    model = str(tmp_path / "model" / "model.pt")
    argv = ["collect", "--attempts", "0", "--policy", "preemptive", "--episodes", "2"]
    argv += ["--seed", seed, "--model", model, "--out", str(pre), "--params"]
    assert main([*argv, str(params_path), "--no-progress"]) == 0
    settings = Settings(
        dict(params["data"]["experiments"]), ContactRule.from_params(params["data"])
    )
    settings = replace(
        settings, experiments={k: v for k, v in settings.experiments.items() if k != "reactive"}
    )
    store = build_store([raw, pre], settings)
    written_pre = store.attempts[store.attempts["experiment"] == "preemptive"]
    live = table.loc[table.policy == "preemptive"]
    assert len(written_pre) == live["attempts"].sum()
    # makespan: samples x the sample period
    spans = written_pre["n_samples"].sum() * params["sim"]["sensor"]["sample_period_s"]
    assert spans == pytest.approx(live["makespan_s"].sum(), abs=1e-6)
    assert (written_pre["detector_n_outputs"] > 0).any()
    ours = sorted(p.relative_to(pre) for p in pre.rglob("*") if p.is_file())
    theirs = sorted(
        p.relative_to(tmp_path / "closed_loop_raw")
        for p in (tmp_path / "closed_loop_raw").rglob("*")
        if p.is_file()
    )
    assert ours == theirs and len(ours) == len(written_pre) + 2  # + manifest and io.MARKER
    for rel in ours:
        assert (pre / rel).read_bytes() == (tmp_path / "closed_loop_raw" / rel).read_bytes()


def test_preemptive_collection_needs_a_detector(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    argv = ["collect", "--out", str(tmp_path / "x"), "--params", str(_params(tmp_path))]
    assert main([*argv, "--policy", "preemptive", "--episodes", "1"]) == 2
    assert "--policy preemptive needs --model" in caplog.text
    assert not (tmp_path / "x").exists()
