"""The calculator through `preempt.cli.main`, words and JSON."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml

from preempt.cli import main
from preempt.paths import PROJECT_ROOT

PRE = [
    "--p-tp", "0.3", "--p-fn", "0.05", "--p-tn", "0.25", "--p-fp", "0.05",
    "--p-ncs", "0.15", "--p-ncf", "0.2", "--mts", "40", "--mtf", "60", "--mtn", "36.26",
]  # fmt: skip


def _json(capsys) -> dict:
    return json.loads(capsys.readouterr().out)


def test_reactive_json(capsys) -> None:
    argv = ["makespan", "reactive", "--p-success", "0.5", "--mts", "40", "--mtf", "60"]
    assert main([*argv, "--json", "--simulate", "20000", "--seed", "3"]) == 0
    out = _json(capsys)
    assert out["derived_s"] == pytest.approx((1 + 20 + 30) / 0.5)
    assert out["printed_s"] == pytest.approx(out["derived_s"])
    assert out["continuous_s"] == pytest.approx(100.0)
    assert abs(out["monte_carlo_s"] - 100.0) < 4.5 * out["monte_carlo_se_s"]


def test_preemptive_json_and_words(capsys) -> None:
    assert main(["makespan", "preemptive", *PRE, "--json"]) == 0
    out = _json(capsys)
    assert out["regime"] == "valid"
    assert out["derived_s"] == pytest.approx((1 + 40 * 0.45 + 36.26 * 0.3 + 60 * 0.25) / 0.45)
    assert out["printed_s"] < out["derived_s"]
    assert out["reactive_baseline"]["derived_s"] == pytest.approx((1 + 20 + 30) / 0.5)
    assert out["preemption_saves_time"] is (out["saved_s"] > 0)
    assert "monte_carlo_s" not in out
    assert main(["makespan", "preemptive", *PRE]) == 0
    words = capsys.readouterr().out
    assert "as printed" in words and "Reactive baseline" in words


def test_bad_distribution_exit_code(capsys, caplog) -> None:
    argv = ["makespan", "preemptive", *PRE]
    argv[argv.index("--p-ncf") + 1] = "0.3"
    assert main(argv) == 2
    assert "sum to" in caplog.text
    assert capsys.readouterr().out == ""


def test_observed_and_decide(tmp_path: Path, capsys) -> None:
    f = tmp_path / "obs.yaml"
    f.write_text(yaml.safe_dump({
        "counts": {"tp": 30, "fn": 5, "tn": 25, "fp": 5, "ncs": 15, "ncf": 20},
        "times": {"mts_s": 40.0, "mtf_s": 60.0, "mtn_s": {"mean": 36.26, "n": 30}},
    }))  # fmt: skip
    assert main(["makespan", "observed", str(f), "--json"]) == 0
    out = _json(capsys)
    assert out["attempts_observed"] == 100
    assert out["inputs"]["p_tp"] == pytest.approx(0.3)
    assert main(["makespan", "decide", str(f), "--json", "--draws", "2000"]) == 0
    d = _json(capsys)
    assert 0.0 <= d["p_preemption_faster"] <= 1.0
    assert d["recommend_preemption"] is (d["p_preemption_faster"] > 0.95)
    f.write_text("counts: [1, 2\n")
    assert main(["makespan", "observed", str(f)]) == 2


def test_graph_and_derive(tmp_path: Path, capsys) -> None:
    f = tmp_path / "g.json"
    f.write_text(json.dumps({
        "states": [{"name": "Run"}, {"name": "T", "dwell_s": 10.0},
                   {"name": "Done", "absorbing": True}, {"name": "Broken", "absorbing": True}],
        "edges": [
            {"src": "Run", "dst": "T", "prob": 1.0, "kind": "success"},
            {"src": "T", "dst": "Done", "prob": 0.5, "kind": "success"},
            {"src": "T", "dst": "Broken", "prob": 0.1, "kind": "catastrophic"},
            {"src": "T", "dst": "Run", "prob": 0.4, "kind": "failure"},
        ],
    }))  # fmt: skip
    assert main(["makespan", "graph", str(f), "--json", "--given", "Done"]) == 0
    out = _json(capsys)
    assert out["absorption"]["Done"] == pytest.approx(0.5 / 0.6)
    assert out["time_to_absorption_continuous_s"] == pytest.approx(10.0 / 0.6)
    assert out["given"]["continuous_s"] == pytest.approx(10.0 / 0.6)  # memoryless attempts
    assert main(["makespan", "derive", "--json"]) == 0
    d = _json(capsys)
    assert d["Eq. 9 (reactive)"]["agrees_with_printed"] is True
    assert d["Eq. 1 (preemptive)"]["agrees_with_printed"] is False


def test_stage_via_cli(tmp_path: Path, stats_file: Path) -> None:
    argv = [
        "makespan", "stage", "--stats", str(stats_file),
        "--params", str(PROJECT_ROOT / "params.yaml"),
        "--metrics", str(tmp_path / "m.json"), "--sweep", str(tmp_path / "s.csv"),
        "--headline", str(tmp_path / "h.json"),
    ]  # fmt: skip
    assert main([*argv, "--placeholder-predictor"]) == 0
    assert (tmp_path / "s.csv").stat().st_size > 0
    numbers = json.loads((tmp_path / "m.json").read_text())
    assert numbers["operating_point"]["predictor_is_placeholder"]
    assert json.loads((tmp_path / "h.json").read_text()) == {
        "model_eq9_s": numbers["reactive"]["derived_s"],
        "model_eq1_s": numbers["preemptive"]["derived_s"],
        "model_saved_s": numbers["saved_s"],
    }


@pytest.mark.parametrize("drop", ["--stats", "--params", "--metrics", "--sweep", "--headline"])
def test_stage_paths_are_required(drop: str, tmp_path: Path, capsys) -> None:
    argv = [
        "makespan", "stage", "--stats", "s.json", "--params", "p.yaml",
        "--metrics", "m.json", "--sweep", "s.csv", "--headline", "h.json",
        "--placeholder-predictor",
    ]  # fmt: skip
    i = argv.index(drop)
    with pytest.raises(SystemExit) as exc:
        main(argv[:i] + argv[i + 2 :])
    assert exc.value.code == 2
    assert f"the following arguments are required: {drop}" in capsys.readouterr().err


def test_stage_needs_a_predictor_named(tmp_path: Path, stats_file: Path, capsys) -> None:
    argv = [
        "makespan", "stage", "--stats", str(stats_file),
        "--params", str(PROJECT_ROOT / "params.yaml"),
        "--metrics", str(tmp_path / "m.json"), "--sweep", str(tmp_path / "s.csv"),
        "--headline", str(tmp_path / "h.json"),
    ]  # fmt: skip
    for extra in ([], ["--placeholder-predictor", "--operating-point", "op.json"]):
        with pytest.raises(SystemExit) as exc:
            main([*argv, *extra])
        assert exc.value.code == 2
    err = capsys.readouterr().err
    assert "one of the arguments --operating-point --placeholder-predictor is required" in err
    assert "not allowed with argument" in err
    assert not (tmp_path / "m.json").exists()


@pytest.mark.parametrize(
    "sub", ["derive", "reactive", "preemptive", "observed", "decide", "graph", "stage"]
)
def test_help_everywhere(sub: str, capsys) -> None:
    with pytest.raises(SystemExit) as exc:
        main(["makespan", sub, "--help"])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    assert "usage" in out
    assert f"Example:\n  preempt makespan {sub} " in out  # each subcommand shows one
