"""The whole pipeline on the real data (from the mirror), CI-sized, in a throw-away copy.

The acceptance test of the project: `dvc repro` runs every stage from fetch to the last
figure with a small training configuration (`train=ci`, `ablation=ci`, `zoo=ci`, a
few simulated attempts) from no lock; every figure exists and is not blank; every results
row has a reproduced value; afterwards `dvc status` is clean and a second `dvc repro` runs
nothing. Skipped without the mirror; CI has it.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pytest
import yaml
from golden import (
    differences,
    expected_outputs,
    lock_outputs,
    numerics_probe,
    read_golden,
    write_golden,
)
from PIL import Image
from pipeline_copy import copy_project, run_dvc

pytestmark = [pytest.mark.realdata, pytest.mark.slow]

#: CI-sized overrides of conf/ (the default is the paper's full configuration)
CI_OVERRIDES = [
    "train=ci",
    "ablation=ci",
    "zoo=ci",
    "sim.calibration.attempts=4",
    "sim.collect.training_attempts=8",
    "sim.collect.reactive_episodes=1",
    "train@sim.closed_loop.train=ci",
    "sim.closed_loop.max_epochs=1",
    "sim.closed_loop.reactive_episodes=2",
    "sim.closed_loop.preemptive_episodes=2",
]


@pytest.fixture(scope="module")
def repro(tmp_path_factory: pytest.TempPathFactory, mirror: Path) -> Path:
    repo = copy_project(tmp_path_factory.mktemp("project"))
    # Every stage runs at CI size whatever the lock says. Without the paper's lock DVC
    # re-reads and rewrites a lock that grows stage by stage instead of the paper's
    # ~9,000 lines after each of ~60 stages (about 2.4 s a stage). The lock it writes is
    # then the whole pipeline's, which the second repro and `dvc status` check.
    (repo / "dvc.lock").unlink()
    from preempt import config

    params = config.compose(CI_OVERRIDES, config_dir=repo / "conf")
    (repo / "params.yaml").write_text(config.dump_params(params))
    # The evaluation's bytes depend on the torch and BLAS thread counts (decision 0043): the
    # golden sets are those of one thread, as `make test` runs, however pytest is started.
    env = {"PREEMPT_DATA_MIRROR": str(mirror), "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
    done = run_dvc(repo, "repro", env=env, timeout=1500)
    assert done.returncode == 0, done.stdout[-5000:] + done.stderr[-5000:]
    return repo


def _figure_pngs(repo: Path) -> list[Path]:
    stages = yaml.safe_load((repo / "dvc.yaml").read_text())["stages"]
    pngs = []
    for name, stage in stages.items():
        if name.startswith("fig"):
            for out in stage.get("outs", []):
                path = next(iter(out)) if isinstance(out, dict) else out
                if path.endswith(".png"):
                    pngs.append(repo / path)
    return pngs


def test_every_figure_exists_and_is_not_blank(repro: Path) -> None:
    pngs = _figure_pngs(repro)
    names = {png.stem for png in pngs}
    assert {
        "fig1_sequence",
        "fig2a_mdp_reactive",
        "fig2b_mdp_preemptive",
        "fig2c_timeline",
        "fig2d_timing_confusion",
        "fig3a_mjp_reactive",
        "fig3b_mjp_preemptive",
        "fig4a_setup",
        "fig4b_network",
        "fig4c_behavior_tree",
        "fig5a_unclassified",
        "fig5b_true_negative",
        "fig5c_false_positive",
        "fig5d_makespan_histogram",
        "fig6_sweep",
        "fig_training_curves",
        "fig_ablation",
        "fig_threshold",
        "fig_model_vs_experiment",
        "fig_adoption_decision",
        "fig_sim_calibration",
        "fig_sim_closed_loop",
        "fig_trajectories",
    } <= names, names
    for png in pngs:
        assert png.exists(), png
        pixels = np.asarray(Image.open(png).convert("L"), dtype=float)
        assert pixels.std() > 5.0 and (pixels < 128).mean() > 0.002, f"{png.name} looks blank"


def test_every_row_reproduced(repro: Path) -> None:
    rows = json.loads((repro / "paper_figures/results.json").read_text())
    ids = {r["id"] for r in rows}
    assert {
        "training_failure_rate",
        "reactive_p_fail",
        "reactive_p_success",
        "reactive_mts_s",
        "reactive_mtf_s",
        "reactive_makespan_mean_s",
        "reactive_makespan_sd_s",
        "preemptive_makespan_mean_s",
        "preemptive_makespan_sd_s",
        "makespan_savings_pct",
        "kruskal_wallis_p",
        "eq9_reactive_predicted_s",
        "eq9_error_pct",
        "eq1_printed_vs_derived",
        "fcn_parameters",
        "confusion_tp",
        "confusion_fn",
        "confusion_tn",
        "confusion_fp",
        "confusion_ncs",
        "confusion_ncf",
        "mts_s",
        "mtf_s",
        "mtn_s",
        "mtp_s",
        "eq1_predicted_preemptive_s",
        "eq1_error_pct",
        "authors_detector_mtn_s",
        "detector_agreement_pct",
        "reactive_episodes",
        "preemptive_episodes",
        "abstract_reactive_makespan_s",
        "abstract_preemptive_makespan_s",
        "sample_period_ms",
        "replay_makespan_mean_s",
        "oracle_makespan_s",
        "eq1_authors_detector_s",
        "authors_first_output_after_contact_s",
        "best_detector",
        "best_eq1_predicted_preemptive_s",
        "optimised_threshold",
        "eq1_optimised_preemptive_s",
        "ablation_sampling_makespan_diff_s",
        "ablation_model_makespan_diff_s",
    } <= ids
    # MTP (MTN) is undefined for a detector that never says Pos (Neg), as the barely
    # trained CI-sized one may; any other missing value is a failure.
    counts = json.loads((repro / "metrics/detect.json").read_text())["held_out"]["counts"]
    undefined = {"mtp_s"} if counts["tp"] + counts["fp"] == 0 else set()
    undefined |= {"mtn_s"} if counts["tn"] + counts["fn"] == 0 else set()
    missing = [r["id"] for r in rows if not isinstance(r["reproduced"], int | float)]
    assert set(missing) <= undefined, missing
    stats = json.loads((repro / "metrics/experiment_stats.json").read_text())
    assert stats["reactive"]["episodes"] == 120 and stats["preemptive"]["episodes"] == 120
    assert stats["training"]["attempts"] == 250


def test_second_repro_does_nothing(repro: Path) -> None:
    status = run_dvc(repro, "status")
    assert status.returncode == 0 and "up to date" in status.stdout.lower(), status.stdout
    again = run_dvc(repro, "repro")
    assert again.returncode == 0, again.stderr
    assert "Running stage" not in again.stdout, again.stdout


def test_outputs_match_golden(repro: Path) -> None:
    """Every output's bytes as committed in tests/golden_ci_outputs.json (`make golden`)."""
    actual = lock_outputs(repro / "dvc.lock")
    golden = read_golden()
    probe = numerics_probe()
    update = os.environ.get("PREEMPT_UPDATE_GOLDEN")
    if update in ("1", "machine"):
        write_golden(actual, golden["unhashed"], probe=probe, add_machine=update == "machine")
        return
    changed = differences(actual, golden, probe)
    _, which = expected_outputs(golden, probe)
    assert not changed, (
        f"outputs of the CI-sized pipeline differ from tests/golden_ci_outputs.json, {which} "
        f"(this machine's numerics: {probe}):\n"
        + "\n".join(changed)
        + "\nif the change is intended, run `make golden` and commit the file with it; if"
        " only the CPU differs (the same commit passes on another machine type, decision"
        " 0043), `make golden-machine` adds this machine's set"
    )
