"""The results-table contract: rows validate, fragments merge, Markdown renders."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from preempt.paths import PROJECT_ROOT
from preempt.report import rows as results


def test_row_rejects_non_finite() -> None:
    with pytest.raises(results.ResultsError):
        results.Row("x", "q", float("nan"), 1.0, "s")


def test_merge_refuses_duplicate_ids() -> None:
    a = results.Fragment(rows=[results.Row("x", "q", 1.0, 1.0, "s")])
    with pytest.raises(results.ResultsError, match="two stages"):
        results.merge([a, a])


def test_roundtrip_and_render(tmp_path: Path) -> None:
    frag = results.Fragment(
        rows=[
            results.Row("m", "mean", 100.0, 101.0, "s", "timestamps"),
            results.Row("n", "count", None, 3, "", ""),
        ],
        sections=[results.Section("Algebra", "x = y")],
    )
    frag.write(tmp_path / "f.json")
    back = results.Fragment.read(tmp_path / "f.json")
    assert back == frag
    results.write_table(back, tmp_path / "r.json", tmp_path / "r.md", tmp_path / "m.json")
    assert json.loads((tmp_path / "m.json").read_text())["n"] == {"reproduced": 3, "paper": None}
    rows = json.loads((tmp_path / "r.json").read_text())
    assert [r["id"] for r in rows] == ["m", "n"] and rows[1]["paper"] is None
    md = (tmp_path / "r.md").read_text()
    assert "| `m` | mean | 100 | 101 | s | +1.0 | timestamps |" in md and "## Algebra" in md
    assert "| `n` | count | — | 3 |" in md


def test_read_names_bad_file(tmp_path: Path) -> None:
    bad = tmp_path / "bad.json"
    bad.write_text("{}")
    with pytest.raises(results.ResultsError, match=r"bad\.json"):
        results.Fragment.read(bad)


def test_headline_is_the_reproduced_value_of_its_rows() -> None:
    table = results.Fragment(
        rows=[
            results.Row(row_id, "q", 1.0, float(i), "s")
            for i, row_id in enumerate(results.HEADLINE.values())
        ]
    )
    assert list(results.headline(table).values()) == [
        float(i) for i in range(len(results.HEADLINE))
    ]
    with pytest.raises(results.ResultsError, match="eq1_error_pct"):
        results.headline(results.Fragment(rows=table.rows[:-1]))


def test_committed_headline_matches_the_committed_table() -> None:
    figures = PROJECT_ROOT / "paper_figures"
    keyed = json.loads((figures / "metrics.json").read_text())
    headline = json.loads((figures / "headline.json").read_text())
    assert headline == {k: keyed[row_id]["reproduced"] for k, row_id in results.HEADLINE.items()}
