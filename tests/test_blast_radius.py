"""The blast-radius table (docs/blast_radius.md): up to date, and a ratchet on fit stages."""

from __future__ import annotations

from pathlib import Path

import pytest
from dvc.repo import Repo

from preempt import blast_radius as br
from preempt.errors import UserError
from preempt.paths import PROJECT_ROOT

TIMES = PROJECT_ROOT / "docs" / "stage_times.yaml"
TABLE = PROJECT_ROOT / "docs" / "blast_radius.md"
BASE = ("__init__", "columns", "config", "errors", "io", "log", "outpaths", "paths", "progress")
BASE += ("readers", "schema", "timings")  # bounded reading, output checks, the seconds
#: what a fit stage may depend on (issue 24): the data, the networks, the training, the
#: simulator and the behaviour tree, the base modules, and the stage layer's own entry
ALLOWED = (
    "src/preempt/data/",
    "src/preempt/models/",
    "src/preempt/training/",
    "src/preempt/sim/",
    "src/preempt/bt/",
    "src/preempt/stages/__init__.py",
    *(f"src/preempt/{name}.py" for name in BASE),
)


@pytest.fixture(scope="module")
def deps() -> dict[str, list[str]]:
    return br.stage_deps(PROJECT_ROOT)


def fit_stage_modules(stages: list[str]) -> tuple[str, ...]:
    """Each fit stage's own command module (`stages/<name>.py`): what it runs."""
    names = {s.split("@")[0] for s in stages if br.is_fit(s)}
    return tuple(f"src/preempt/stages/{n}.py" for n in sorted(names))


def test_the_committed_table_matches_dvc_yaml(deps: dict[str, list[str]]) -> None:
    assert TABLE.read_text() == br.markdown(deps, PROJECT_ROOT, TIMES), (
        "docs/blast_radius.md is out of date: python -m preempt.blast_radius --dvc dvc.yaml "
        "--times docs/stage_times.yaml --out docs/blast_radius.md"
    )


def test_no_module_outside_the_fitting_makes_a_fit_stage_stale(
    deps: dict[str, list[str]],
) -> None:
    """Issue 24's contract (decision 0040): an edit to the analysis, detection, makespan,
    report or figure code re-runs evaluation stages only, never a training."""
    rows = br.radii(deps, {}, br.modules(PROJECT_ROOT))
    leaks = br.fit_leaks(rows, ALLOWED + fit_stage_modules(list(deps)))
    assert not leaks, (
        f"a fit stage depends on {leaks}: fit stages may read only data/, models/, "
        "training/, sim/, bt/ and the base modules; move the evaluation to a stage that "
        "reads the weights"
    )


def test_a_leak_is_caught() -> None:
    deps = {"train": ["src/preempt/training", "src/preempt/report/x.py"], "fig": ["src/a.py"]}
    rows = br.radii(deps, {}, ["src/preempt/report/x.py", "src/preempt/training/fit.py"])
    assert br.fit_leaks(rows, ALLOWED) == ["src/preempt/report/x.py"]


def test_every_fit_stage_and_timed_stage_exists(deps: dict[str, list[str]]) -> None:
    fits = [s for s in deps if br.is_fit(s)]
    assert {"train", "ablation", "zoo_train@paper_fcn", "crossfit@paper_fcn"} <= set(fits)
    assert "crossfit_extra@khanna_fcn" in fits and "crossfit_pretrain@khanna_fcn" in fits
    assert set(br.load_times(TIMES, deps)) <= set(deps)


def test_a_folder_dep_covers_its_modules_and_no_sibling() -> None:
    assert br.covers("src/preempt/models", "src/preempt/models/fcn.py")
    assert br.covers("src/preempt/models/", "src/preempt/models/sub/x.py")
    assert br.covers("src/preempt/io.py", "src/preempt/io.py")
    assert not br.covers("src/preempt/models", "src/preempt/models_extra.py")
    assert not br.covers("src/preempt/io.py", "src/preempt/io_modes.py")


def test_radii_sum_the_timed_stages_and_count_the_others() -> None:
    deps = {"a": ["src/m"], "b@x": ["src/m/k.py"], "b@y": ["src/m/k.py"], "c": ["src/n.py"]}
    rows = br.radii(deps, {"a": 10.0, "b@x": 5.0}, ["src/m/k.py", "src/n.py", "src/o.py"])
    assert rows == [
        br.Radius("src/m/k.py", ("a", "b@x", "b@y"), 15.0, 1),
        br.Radius("src/n.py", ("c",), 0.0, 1),
        br.Radius("src/o.py", (), 0.0, 0),
    ]
    every = list(deps)
    assert br.compact(("a", "b@x", "b@y"), every) == "`a`, `b@*`"
    assert br.compact(("b@x",), every) == "`b@x`"
    assert br.compact(("fig1", "fig2"), [*every, "fig1", "fig2"]) == "2 fig stages"
    assert br.compact((), every) == "none"


def test_durations_read_as_a_person_says_them() -> None:
    assert [br.duration(s) for s in (40, 552, 8982)] == ["40 s", "9 min 12 s", "2 h 29 min"]


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("stages_s: {nope: 3}\n", "stages_s.nope: no such stage in dvc.yaml"),
        ("stages_s: {train: -1}\n", "stages_s.train = -1: must be seconds"),
        ("stages_s: {train: true}\n", "stages_s.train = True: must be seconds"),
        ("stages_s: {train: 1h}\n", "stages_s.train = '1h': must be seconds"),
        ("- train\n", "needs a mapping `stages_s: {stage: seconds}`"),
        ("stages_s: [\n", "line 2, column 1: not valid YAML"),
    ],
)
def test_a_bad_times_file_is_one_line(tmp_path: Path, text: str, message: str) -> None:
    path = tmp_path / "times.yaml"
    path.write_text(text)
    with pytest.raises(UserError, match=message) as err:
        br.load_times(path, ["train"])
    assert str(err.value).startswith(str(path)) and "\n" not in str(err.value)


def test_foreach_stages_expand_and_the_tool_exits_2_on_bad_input(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    Repo.init(str(tmp_path), no_scm=True)
    (tmp_path / "src").mkdir()
    (tmp_path / "src" / "m.py").write_text("")
    (tmp_path / "dvc.yaml").write_text(
        "stages:\n  fit:\n    foreach: [a, b]\n    do:\n      cmd: echo ${item}\n"
        "      deps: [src]\n"
    )
    (tmp_path / "times.yaml").write_text("stages_s: {fit@a: 60}\n")
    assert br.stage_deps(tmp_path) == {"fit@a": ["src"], "fit@b": ["src"]}
    out = tmp_path / "table.md"
    argv = ["--dvc", str(tmp_path / "dvc.yaml"), "--times", str(tmp_path / "times.yaml")]
    assert br.main([*argv, "--out", str(out)]) == 0
    assert "| `m.py` | `fit@*` | 0 | 1 min 0 s | 1 |" in out.read_text()
    (tmp_path / "times.yaml").write_text("stages_s: {fit@c: 60}\n")
    assert br.main([*argv, "--out", str(out)]) == 2
    assert "stages_s.fit@c: no such stage" in capsys.readouterr().err


def test_dvc_yaml_stays_readable() -> None:
    """dvc.yaml is for a person to read (issue 24: under 700 lines, generated figure stages
    with folder deps): a stage list that grows past it wants foreach/matrix instead."""
    assert len((PROJECT_ROOT / "dvc.yaml").read_text().splitlines()) < 700
