"""One registry of figures: the `figure` command, dvc.yaml's figure stages, the index.

The registry (`preempt.figures.registry`), the figure stages of dvc.yaml and the tables
of `paper_figures/README.md` name the same figures; dvc.yaml's figure stages are exactly
what `preempt figure_stages` generates (each depends on its own inputs and on the package,
which the architecture test checks covers what it imports); the command refuses a
missing, unknown or absent input and a bad model file in one line.
"""

from __future__ import annotations

import importlib
import inspect
import logging
import re
from pathlib import Path
from typing import Any

import pandas as pd
import pytest
import yaml

from preempt.cli import main
from preempt.figures import dvc_stages
from preempt.figures.registry import FIGURES, STORE
from preempt.imports import closure, import_graph, package_modules
from preempt.paths import PROJECT_ROOT

PARAMS = PROJECT_ROOT / "params.yaml"
REGENERATE = "run `preempt figure_stages --dvc dvc.yaml --params params.yaml`"


def _formats() -> tuple[str, ...]:
    return tuple(yaml.safe_load(PARAMS.read_text())["figures"]["formats"])


def _dvc_figure_stages() -> dict[str, Any]:
    stages = yaml.safe_load((PROJECT_ROOT / "dvc.yaml").read_text())["stages"]
    return {k: v for k, v in stages.items() if str(v.get("cmd", "")).startswith("preempt figure ")}


def test_registry_dvc_yaml_and_the_index_list_the_same_figures() -> None:
    readme = (PROJECT_ROOT / "paper_figures" / "README.md").read_text()
    indexed = dict(re.findall(r"^\| [^|]+ \| [^|]+ \| `(fig\w+)` \| `(\w+)\.py` \|", readme, re.M))
    assert list(_dvc_figure_stages()) == list(FIGURES)
    assert indexed == {name: figure.module for name, figure in FIGURES.items()}


def test_dvc_yaml_figure_stages_are_the_generated_ones() -> None:
    generated = dvc_stages.figure_stages(_formats())
    for name, stage in _dvc_figure_stages().items():
        assert stage == generated[name], f"{name} differs from the registry: {REGENERATE}"
    text = (PROJECT_ROOT / "dvc.yaml").read_text()
    assert dvc_stages.splice(text, dvc_stages.render(generated)) == text, REGENERATE


def test_a_stage_depends_on_its_own_inputs_and_params_and_the_package() -> None:
    stages = dvc_stages.figure_stages(_formats())
    sweep = stages["fig6_sweep"]
    assert sweep["deps"] == [
        "metrics/makespan_sweep.csv",
        "metrics/experiment_stats.json",
        "src/preempt",
    ]
    assert sweep["params"] == ["figures"]
    assert stages["fig4b_network"]["deps"] == ["src/preempt"]
    assert stages["fig4b_network"]["params"] == ["figures", "model", "data.window"]
    assert stages["fig2c_timeline"]["deps"][0] == STORE
    outs = [next(iter(o)) for o in stages["fig4c_behavior_tree"]["outs"]]
    assert outs == [f"paper_figures/fig4c_behavior_tree.{s}" for s in ("dot", *_formats())]


def test_the_closure_follows_imports_relative_ones_and_packages(tmp_path: Path) -> None:
    files = {
        "preempt/__init__.py": "",
        "preempt/cli.py": "import preempt.stages.figure\n",
        "preempt/lib/__init__.py": "",
        "preempt/lib/core.py": "X = 1\n",
        "preempt/lib/helper.py": "from . import core\n",
        "preempt/lib/unused.py": "",
        "preempt/stages/__init__.py": "",
        "preempt/stages/figure.py": "from preempt.lib.helper import core\n",
    }
    for rel, text in files.items():
        (tmp_path / rel).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / rel).write_text(text)
    modules = package_modules(tmp_path)
    reached = closure(import_graph(modules), ["preempt.stages.figure"])
    assert reached == {
        "preempt",
        "preempt.lib",
        "preempt.lib.core",
        "preempt.lib.helper",
        "preempt.stages",
        "preempt.stages.figure",
    }


def test_the_writer_replaces_only_the_marked_block(tmp_path: Path) -> None:
    dvc = tmp_path / "dvc.yaml"
    head = "stages:\n  other:\n    cmd: preempt other\n"
    dvc.write_text(f"{head}{dvc_stages.BEGIN}\n  stale: {{}}\n{dvc_stages.END}\n# tail\n")
    args = ["figure_stages", "--dvc", str(dvc), "--params", str(PARAMS)]
    assert main([*args, "--check"]) == 1
    assert main(args) == 0
    assert main([*args, "--check"]) == 0
    text = dvc.read_text()
    assert text.startswith(head) and text.endswith(f"{dvc_stages.END}\n# tail\n")
    assert yaml.safe_load(text)["stages"]["fig6_sweep"] == _dvc_figure_stages()["fig6_sweep"]
    dvc.write_text(head)
    assert main(args) == 2  # no markers: nothing is written
    assert dvc.read_text() == head


@pytest.mark.parametrize("module", sorted({f.module_name for f in FIGURES.values()}))
def test_every_registered_module_draws(module: str) -> None:
    draw = importlib.import_module(module).draw
    assert list(inspect.signature(draw).parameters) == ["name", "inputs", "out", "style", "params"]


def test_help_shows_an_example_and_every_figure_s_inputs(capsys: pytest.CaptureFixture) -> None:
    with pytest.raises(SystemExit) as exc:
        main(["figure", "fig6_sweep", "--help"])
    out = capsys.readouterr().out
    assert exc.value.code == 0
    assert "Example:\n  preempt figure fig6_sweep" in out
    assert re.search(r"fig6_sweep +sweep=metrics/makespan_sweep.csv", out)
    assert re.search(r"fig4c_behavior_tree +\(none\)", out)


def _figure(args: list[str], caplog: pytest.LogCaptureFixture) -> tuple[int, list[str]]:
    caplog.clear()
    with caplog.at_level(logging.ERROR):
        rc = main(["figure", *args, "--params", str(PARAMS)])
    return rc, [r.getMessage() for r in caplog.records if r.levelno >= logging.ERROR]


def test_a_missing_unknown_or_absent_input_is_one_line(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    base = ["fig6_sweep", "--out", str(tmp_path / "f")]
    rc, errors = _figure(base, caplog)
    assert rc == 2 and errors == [
        "preempt figure fig6_sweep: needs --input sweep=metrics/makespan_sweep.csv "
        "--input stats=metrics/experiment_stats.json"
    ]
    rc, errors = _figure([*base, "--input", f"sweep={tmp_path / 'no.csv'}"], caplog)
    assert rc == 2 and len(errors) == 1
    assert f"--input sweep={tmp_path / 'no.csv'}: no such file" in errors[0]
    rc, errors = _figure([*base, "--input", f"table={tmp_path}"], caplog)
    assert rc == 2 and errors == [
        "preempt figure fig6_sweep: no input 'table' (it reads: sweep, stats)"
    ]
    assert not list(tmp_path.glob("f.*"))


def test_a_bad_model_file_is_one_line(tmp_path: Path, caplog: pytest.LogCaptureFixture) -> None:
    decisions = tmp_path / "decisions.csv"
    row = {"attempt_id": 1, "success": False, "code": -1, "duration_s": 30.0}
    row |= {"decision_index": 400, "decision_time_s": 8.0, "source": "ours", "set": "reactive"}
    pd.DataFrame([row]).to_csv(decisions, index=False)
    model = tmp_path / "model.pt"
    model.write_bytes(b"not a checkpoint")
    store = tmp_path / "store"  # an output is never inside an input folder (issue 28)
    store.mkdir()
    args = ["fig5b_true_negative", "--out", str(tmp_path / "f"), "--input", f"store={store}"]
    args += ["--input", f"model={model}", "--input", f"decisions={decisions}"]
    rc, errors = _figure(args, caplog)
    assert rc == 2 and len(errors) == 1
    assert errors[0].startswith(f"fig5b_true_negative: {model}: not a weights-only torch")


#: the figures drawn with panel letters, and their letters (the README must name each)
LETTERED = {
    "fig1_sequence": "ABCDEF",
    "fig5abc_detector_traces": "ABC",
    "fig6_sweep": "ABCDEFGH",
    "fig_threshold": "ABC",
    "fig_sim_closed_loop": "ABCD",
}


def _readme_sections() -> dict[str, str]:
    text = (PROJECT_ROOT / "paper_figures" / "README.md").read_text()
    per_figure = text[text.index("## Per figure") :].split("\n### ")[1:]
    return {
        name: "\n".join(part for part in per_figure if f"`{name}`" in part.splitlines()[0])
        for name in FIGURES
    }


def test_every_figure_has_a_readme_section_that_names_its_panels() -> None:
    sections = _readme_sections()
    assert not [n for n, text in sections.items() if "*Shows*" not in text]
    for name, letters in LETTERED.items():
        unnamed = [
            c for c in letters if not re.search(rf"(?<![\w'’]){c}(?=[,:′ ])", sections[name])
        ]
        assert not unnamed, f"paper_figures/README.md, {name}: panels {unnamed} not described"
