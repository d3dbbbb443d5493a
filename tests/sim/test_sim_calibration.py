"""Calibration table, configuration, the tree on the simulator, rendering."""

from __future__ import annotations

import csv
import json
from dataclasses import replace
from pathlib import Path

import matplotlib.image
import numpy as np
import pandas as pd
import pytest
import yaml

from preempt.bt.fake import ScriptedClassifier
from preempt.bt.runner import run_attempt
from preempt.cli import main
from preempt.config import load_params
from preempt.data.validate import validate_paths
from preempt.figures.sim_calibration import make
from preempt.figures.style import Style
from preempt.report import sim_calibration
from preempt.sim.calibrate import (
    CALIBRATION_COLUMNS,
    calibrate,
    run_attempts,
    summarise,
    write_calibration,
)
from preempt.sim.collect import collect_training
from preempt.sim.config import CalibrationConfig, SimConfig
from preempt.sim.render import STATES, RenderUnavailableError, render_states
from preempt.sim.robot import SimRobot

CFG = SimConfig()
#: the pre-tuning (faster) speeds: 6-13 s attempts, for tests of the machinery
FAST = replace(
    CFG,
    skill=replace(
        CFG.skill,
        descend_speed=0.005,
        contact_force=5.0,
        overshoot=0.002,
        twist_speed=0.5235987755982988,
        lift_speed=0.005,
        push_speed=0.005,
    ),
)


def test_params_yaml_matches_the_defaults() -> None:
    # conf/sim/default.yaml mirrors the dataclass defaults: one source of truth each way;
    # the closed loop's detector is composed from conf/: by default the paper's FCN and
    # training, the same values as the default train stage's, under their own keys
    params = load_params()
    detector = {"model": params["model"], "train": params["train"]}
    expected = replace(CFG, closed_loop=replace(CFG.closed_loop, **detector))
    assert SimConfig.from_mapping(params["sim"]) == expected


def test_unknown_or_bad_keys_are_named() -> None:
    with pytest.raises(ValueError, match=r"sim\.geometry\.chamfr"):
        SimConfig.from_mapping({"geometry": {"chamfr": 0.001}})
    with pytest.raises(ValueError, match=r"sim\.bogus"):
        SimConfig.from_mapping({"bogus": 1})
    with pytest.raises(ValueError, match="whole number"):
        SimConfig.from_mapping({"timestep": 0.0015})


def test_attempts_do_not_depend_on_the_worker_count() -> None:
    tasks = [(0.875, i, 0.0004 * i, -0.0003 * i, 100 + i) for i in range(4)]
    one = run_attempts(FAST, tasks, workers=1)
    two = run_attempts(FAST, tasks, workers=2)
    assert one == two
    assert [r["attempt"] for r in one] == [0, 1, 2, 3]


def test_summary_rates_intervals_and_capture_fit(tmp_path: Path) -> None:
    rng = np.random.default_rng(0)
    rows = []
    for level in (0.5, 1.0):
        for i, (ox, oy) in enumerate(rng.normal(0.0, level, (200, 2))):
            r = float(np.hypot(ox, oy))
            rows.append(
                {
                    "noise_sd_mm": level,
                    "attempt": i,
                    "offset_x_mm": ox,
                    "offset_y_mm": oy,
                    "offset_mm": r,
                    "success": int(r < 1.1),  # a sharp 1.1 mm capture radius
                    "iterations": 1,
                    "duration_s": 5.0,
                }
            )
    summary = summarise(rows, CFG)
    assert summary["r50_mm"] == pytest.approx(1.1, abs=0.05)
    for level in summary["levels"]:
        assert level["attempts"] == 200
        assert level["ci95_low"] < level["success_rate"] < level["ci95_high"]
        assert level["rayleigh_prediction"] == pytest.approx(level["success_rate"], abs=0.08)
    write_calibration(rows, summary, tmp_path)
    with (tmp_path / "calibration.csv").open() as fh:
        table = list(csv.DictReader(fh))
    assert len(table) == 400 and tuple(table[0]) == CALIBRATION_COLUMNS
    assert json.loads((tmp_path / "calibration.json").read_text())["levels"][0]["attempts"] == 200


@pytest.mark.slow  # over ~7 s: make test runs it, make check does not
def test_tiny_calibration_orders_noise_levels() -> None:
    cfg = replace(
        CFG, calibration=CalibrationConfig(noise_levels_mm=(0.0, 3.0), attempts=3, workers=1)
    )
    rows, summary = calibrate(cfg, seed=1)
    rates = {lv["noise_sd_mm"]: lv["success_rate"] for lv in summary["levels"]}
    assert rates[0.0] == 1.0
    assert rates[3.0] < 1.0  # 3 mm noise: offsets mostly beyond the ~1.1 mm capture radius
    assert len(rows) == 6


def test_the_behaviour_tree_runs_on_the_simulator() -> None:
    robot = SimRobot(CFG, hole_offset=(0.0, 0.0))
    record = run_attempt(robot, ScriptedClassifier(at=None), policy="reactive")
    assert record.outcome == "success" and robot.seated()
    robot.reset(0, hole_offset=(0.003, 0.0))
    record = run_attempt(robot, ScriptedClassifier(at=None), policy="reactive")
    assert record.outcome == "failure" and not robot.seated()
    assert record.iterations == 6


def test_render_states_writes_six_distinct_pngs(tmp_path: Path) -> None:
    try:
        paths = render_states(tmp_path, CFG, width=96, height=72)
    except RenderUnavailableError as err:
        pytest.skip(str(err))
    images = {name: matplotlib.image.imread(paths[name]) for name in STATES}
    assert all(img.shape[:2] == (72, 96) for img in images.values())
    assert not np.array_equal(images["setup"], images["approach"])
    assert not np.array_equal(images["seated"], images["failed"])


def test_collect_writes_valid_reproducible_dataset_csvs(tmp_path: Path) -> None:
    runs = []
    for name in ("a", "b"):
        done = collect_training(FAST, tmp_path / name, 3, seed=5)
        files = sorted((tmp_path / name / "Twist-Training").glob("*.csv"))
        runs.append([f.read_bytes() for f in files])
        assert len(files) == 3
        checked, problems = validate_paths([tmp_path / name / "Twist-Training"])
        assert checked == 3 and problems == []
        for attempt, data in zip(done, runs[-1], strict=True):
            lines = data.decode().splitlines()
            assert len(lines) == len(attempt.frame)
            assert {line.rsplit(",", 2)[1] for line in lines} == {str(attempt.label)}
            assert lines[0].endswith(",-50")
    assert runs[0] == runs[1]


def test_cli_stages_end_to_end(tmp_path: Path) -> None:
    params = load_params()
    params["sim"]["calibration"] = {"noise_levels_mm": [0.875], "attempts": 2, "workers": 1}
    params["sim"]["skill"].update({k: getattr(FAST.skill, k) for k in params["sim"]["skill"]})
    params["sim"]["collect"]["workers"] = 1
    path = tmp_path / "params.yaml"
    path.write_text(yaml.safe_dump(params))
    argv = ["sim_calibration", "--out", str(tmp_path / "cal"), "--params", str(path)]
    assert main(argv) == 0
    summary = json.loads((tmp_path / "cal" / "calibration.json").read_text())
    rows = sim_calibration.fragment({"sim_calibration": summary}, params).rows
    assert [r.id for r in rows] == ["sim_failure_rate"] and rows[0].paper == 0.436
    (level,) = summary["levels"]
    assert rows[0].reproduced == 1.0 - level["success_rate"]

    out = tmp_path / "collected"
    argv = ["collect", "--out", str(out), "--params", str(path), "--attempts", "2"]
    assert main([*argv, "--episodes", "1"]) == 0
    summary = json.loads((out / "collect.json").read_text())["summary"]
    assert summary["training"]["attempts"] == 2
    assert summary["reactive"]["episodes"] == 1
    assert len(list((out / "Twist-Reactive-Verification").glob("*.csv"))) >= 1


def test_calibration_figure_draws(tmp_path: Path) -> None:
    rng = np.random.default_rng(1)
    rows = []
    for level in (0.5, 0.875, 1.5):
        for i, (ox, oy) in enumerate(rng.normal(0.0, level, (40, 2))):
            r = float(np.hypot(ox, oy))
            values = (level, i, ox, oy, r, int(r < 1.0), 1, 5.0)
            rows.append(dict(zip(CALIBRATION_COLUMNS, values, strict=True)))
    summary = summarise(rows, CFG)
    written = make(summary, pd.DataFrame(rows), tmp_path / "cal", Style(), 0.436, 0.875)
    assert written["png"].stat().st_size > 10_000 and written["pdf"].exists()
