"""The notebooks run top to bottom and are stored without outputs.

They execute against the small synthetic store (`PREEMPT_NOTEBOOK_SYNTHETIC=1`, see
`preempt.figures.sources`) so the test does not depend on which pipeline outputs exist;
each takes a few seconds (kernel start included). A notebook that reads the store says
so first (`preempt.figures.banner`); notebook 02 passes the committed operating point to
the calculator at full precision.
"""

from __future__ import annotations

import json
from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

from preempt.figures.banner import HEADLINE, synthetic_banner
from preempt.paths import PROJECT_ROOT

pytestmark = pytest.mark.slow  # integration: a Jupyter kernel per notebook

NOTEBOOKS = sorted((PROJECT_ROOT / "notebooks").glob("*.ipynb"))
REQUIRED = ("01_dataset_exploration", "02_makespan_model", "03_detector_on_attempts")
#: the notebooks that draw the store (the others read committed metrics only)
READ_THE_STORE = {"01_dataset_exploration", "03_detector_on_attempts"}


def test_required_notebooks_exist() -> None:
    assert {p.stem for p in NOTEBOOKS} >= set(REQUIRED)


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_stored_without_outputs(path: Path) -> None:
    nb = nbformat.read(path, as_version=4)
    for i, cell in enumerate(nb.cells):
        if cell.cell_type == "code":
            assert cell.outputs == [], f"{path.name} cell {i}: has stored outputs (clear them)"
            assert cell.execution_count is None, f"{path.name} cell {i}: has an execution count"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_runs_on_synthetic_data(path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("PREEMPT_NOTEBOOK_SYNTHETIC", "1")
    monkeypatch.setenv("MPLBACKEND", "module://matplotlib_inline.backend_inline")
    nb = nbformat.read(path, as_version=4)
    client = NotebookClient(
        nb, timeout=60, kernel_name="python3", resources={"metadata": {"path": str(path.parent)}}
    )
    client.execute()  # raises CellExecutionError naming the failing cell
    outputs = [out for cell in nb.cells if cell.cell_type == "code" for out in cell.outputs]
    assert any("image/png" in out.get("data", {}) for out in outputs), f"{path.name}: no figure"
    shown = [out.get("data", {}) for out in outputs]
    banners = [i for i, data in enumerate(shown) if HEADLINE in data.get("text/html", "")]
    if path.stem in READ_THE_STORE:
        assert banners == [0], f"{path.name}: the synthetic banner is not the first output"
        assert "dvc repro preprocess" in shown[0]["text/html"]
        assert "29-attempt synthetic store" in shown[0]["text/plain"]
    else:
        assert banners == [], f"{path.name}: reads no store, yet shows the synthetic banner"
    if path.stem == "02_makespan_model":
        point = json.loads((PROJECT_ROOT / "metrics/detect_operating_point.json").read_text())
        markdown = "".join(data.get("text/markdown", "") for data in shown)
        assert f"--catch-rate {point['neg_given_failure']!r}" in markdown  # full precision


def test_banner_only_for_a_synthetic_store(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    monkeypatch.delenv("PREEMPT_NOTEBOOK_SYNTHETIC", raising=False)
    monkeypatch.setattr("preempt.figures.banner.project_file", lambda relative: tmp_path)
    assert synthetic_banner() is None
    monkeypatch.setattr("preempt.figures.banner.project_file", lambda relative: None)
    banner = synthetic_banner()
    assert banner is not None and "this clone has no data/store" in banner["text/plain"]


#: notebook 02's operating point as a 6-digit writer leaves it: Neg + Pos of the failures
#: sum to 1.00000046 (the CI-sized training's point that once crashed the notebook)
ROUNDED_POINT = """
_committed = committed


def committed(relative):
    data = _committed(relative)
    if relative.endswith("detect_operating_point.json"):
        data = {**data, "neg_given_failure": 0.991736, "pos_given_failure": 0.00826446}
    return data
"""


def test_makespan_notebook_rescales_a_rounded_point() -> None:
    """Its set-up, the point and the calculator's cells, at ROUNDED_POINT: the note is shown
    and the calculator accepts the rescaled rates (the notebook's `run` asserts exit 0)."""
    path = PROJECT_ROOT / "notebooks" / "02_makespan_model.ipynb"
    nb = nbformat.read(path, as_version=4)
    setup, point, calculator = nb.cells[1], nb.cells[3], nb.cells[5]
    calculator.source = calculator.source.split("\nfrom preempt.makespan import formulas")[0]
    nb.cells = [setup, nbformat.v4.new_code_cell(ROUNDED_POINT), point, calculator]
    client = NotebookClient(
        nb, timeout=60, kernel_name="python3", resources={"metadata": {"path": str(path.parent)}}
    )
    client.execute()
    shown = [out.get("data", {}).get("text/markdown", "") for out in nb.cells[2].outputs]
    note = "neg_given_failure + pos_given_failure = 1.000000460000: rates rounded"
    assert any(note in text for text in shown), shown
    command = "".join(out.get("data", {}).get("text/markdown", "") for out in nb.cells[3].outputs)
    assert "--undecided-failure-rate 0.0 " in command  # the rescaled rates leave none
