"""The erratum figure: Eq. 1 as printed against derived, across P_NCF."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from matplotlib.text import Text

from preempt.figures import erratum
from preempt.figures.print_size import measure_pdf
from preempt.figures.style import SUBSCRIPT_TEXT_PT, FigureInputError, Style, subscripted
from preempt.makespan import formulas
from preempt.makespan.params import PredictorRates
from preempt.makespan.sweep import OperatingPoint, sweep

OP = OperatingPoint(0.5, 32.0, 69.0, 21.0, PredictorRates(0.43, 0.22, 0.9, 0.06))


def _table():
    return sweep(OP, parameters=("neg_given_failure", "mtn_s"), points=21, time_factor=3.0)


def test_printed_and_derived_agree_only_without_unclassified_failures() -> None:
    rows = erratum.curve(_table())
    assert rows["p_ncf"].is_monotonic_increasing and rows["p_ncf"].iloc[0] == pytest.approx(0)
    assert rows["error_pct"].iloc[0] == pytest.approx(0.0, abs=1e-9)
    assert (rows["error_pct"].iloc[1:] < 0).all()  # printed omits P_NCF: too small
    assert rows["error_pct"].is_monotonic_decreasing
    here = rows[rows["is_experimental"]].iloc[0]
    p = OP.preemptive()
    assert here["p_ncf"] == pytest.approx(p.p_ncf)
    assert here["preemptive_printed_s"] == pytest.approx(formulas.eq1_printed_for(p))
    assert here["preemptive_s"] == pytest.approx(formulas.preemptive_makespan(p, 1.0))


def test_erratum_png_at_single_column(tmp_path: Path, readable_png: Callable[[Path], None]) -> None:
    out = erratum.make(_table(), tmp_path / "e", Style(dpi=60, formats=("png", "pdf")))
    readable_png(out["png"])
    size = measure_pdf(out["pdf"])
    assert size.width_in <= 3.51 and size.min_font_pt >= 7.0 - 0.01  # subscripts too


def test_erratum_writes_subscripts_as_subscripts(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    drawn = []
    monkeypatch.setattr(erratum, "save_figure", lambda fig, out, style: drawn.append(fig) or {})
    erratum.make(_table(), tmp_path / "e", Style())
    texts = [t for t in drawn[0].findobj(Text) if t.get_text()]
    assert not [t.get_text() for t in texts if "P_" in t.get_text().replace("P_{", "")]
    sub = [t for t in texts if subscripted("P", "NCF") in t.get_text()]
    assert len(sub) == 2 and all(t.get_fontsize() == SUBSCRIPT_TEXT_PT for t in sub)


def test_erratum_refuses_a_table_it_cannot_read() -> None:
    table = _table()
    with pytest.raises(FigureInputError, match="no neg_given_failure rows"):
        erratum.curve(table[table["parameter"] == "mtn_s"])
    with pytest.raises(FigureInputError, match=r"lacks columns.*p_ncf"):
        erratum.curve(table.drop(columns="p_ncf"))
    off = table.assign(regime=np.where(table["parameter"] == "neg_given_failure", "both", "valid"))
    with pytest.raises(FigureInputError, match=r"off Eq\. 1's chain"):
        erratum.curve(off)
