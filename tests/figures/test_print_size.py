"""Every registered figure prints at its stated width, at most 9 in tall, text >= 7 pt.

Measured from the saved PDF in `paper_figures/` (page size and every drawn glyph run's
font size, `preempt.figures.print_size`), the file a reader prints. The committed files
are what the committed code draws: tests/test_lock_fresh.py fails when a figure stage is
stale, so together the two check the drawing code. The measurement itself is checked
on figures drawn here.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import pytest

from preempt.figures.print_size import PrintSize, measure_pdf, print_problems, stream_font_sizes
from preempt.figures.registry import FIGURES, OUT_DIR
from preempt.figures.style import MAX_HEIGHT_IN, MIN_FONT_PT, PRINT_WIDTHS, Style, save_figure
from preempt.paths import PROJECT_ROOT

#: Figures not yet redrawn at print size (issue 15): shrink as they land. Strict xfail,
#: so a figure that comes to pass must leave this set.
NOT_YET_AT_PRINT_SIZE: frozenset[str] = frozenset()


def _cases() -> list:
    return [
        pytest.param(
            name,
            marks=pytest.mark.xfail(strict=True, reason="not yet at print size (issue 15)")
            if name in NOT_YET_AT_PRINT_SIZE
            else (),
        )
        for name in FIGURES
    ]


@pytest.mark.parametrize("name", _cases())
def test_every_figure_prints_at_its_width_with_legible_text(name: str) -> None:
    figure = FIGURES[name]
    assert figure.width in PRINT_WIDTHS, f"{name}: width {figure.width!r}"
    pdf = PROJECT_ROOT / OUT_DIR / f"{name}.pdf"
    size = measure_pdf(pdf)
    assert size.min_font_pt is not None, f"{pdf}: no text found"
    problems = print_problems(size, PRINT_WIDTHS[figure.width], MIN_FONT_PT, MAX_HEIGHT_IN)
    assert not problems, f"{pdf} ({figure.width} column): {'; '.join(problems)}"


def test_the_exceptions_are_registered_figures() -> None:
    assert set(FIGURES) >= NOT_YET_AT_PRINT_SIZE


def _drawn(tmp_path: Path, *texts: tuple[float, float, float]) -> PrintSize:
    """A single-column figure with a text of size s at figure position (x, y) per tuple."""
    style = Style(dpi=50, formats=("png", "pdf"))
    fig, ax = style.print_figure("single", 2.0)
    ax.plot([0, 1], [0, 1])
    ax.set_xlabel("time (s)")
    ax.set_ylabel("makespan (s)")  # rotated: the text matrix carries the rotation only
    for x, y, s in texts:
        fig.text(x, y, "note", fontsize=s)
    return measure_pdf(save_figure(fig, tmp_path / "f", style)["pdf"])


def test_the_measurement_reads_width_and_smallest_text(tmp_path: Path) -> None:
    size = _drawn(tmp_path, (0.5, 0.5, 9.0))
    assert size.width_in <= PRINT_WIDTHS["single"] + 0.01
    assert size.min_font_pt == pytest.approx(Style().small_font)  # the tick labels
    assert print_problems(size, PRINT_WIDTHS["single"], MIN_FONT_PT) == []
    small = _drawn(tmp_path, (0.5, 0.5, 5.5))
    assert small.min_font_pt == pytest.approx(5.5)
    assert print_problems(small, 3.5, MIN_FONT_PT) == ["text of 5.5 pt, under 7 pt"]
    plt.close("all")


def test_a_figure_over_the_height_rule_is_named(tmp_path: Path) -> None:
    style = Style(dpi=50, formats=("png", "pdf"))
    fig, ax = style.figure(figsize=(3.0, 9.5))
    ax.set_xlabel("time (s)")
    for y, va in ((0.0, "bottom"), (1.0, "top")):  # the tight box keeps the full height
        fig.text(0.5, y, "edge", va=va)
    tall = measure_pdf(save_figure(fig, tmp_path / "tall", style)["pdf"])
    assert print_problems(tall, 3.5, MIN_FONT_PT) == []  # no height rule asked for
    problems = print_problems(tall, 3.5, MIN_FONT_PT, MAX_HEIGHT_IN)
    assert len(problems) == 1 and "tall, over 9.00 in" in problems[0]
    with pytest.raises(ValueError, match=r"at most 9\.0 in"):
        style.print_figure("double", MAX_HEIGHT_IN + 0.5)


def test_text_beyond_the_edge_widens_the_saved_figure(tmp_path: Path) -> None:
    wide = _drawn(tmp_path, (1.1, 0.5, 8.0))  # the tight box grows to hold it
    assert wide.width_in > PRINT_WIDTHS["single"] + 0.1
    assert "over its 3.50 in" in print_problems(wide, 3.5, MIN_FONT_PT)[0]


def test_scaling_by_the_transformation_and_text_matrix() -> None:
    stream = (
        b"q 0.5 0 0 0.5 10 10 cm BT /F1 14 Tf 0 0 Td (a\\)b) Tj ET Q\n"
        b"BT /F1 1 Tf 9 0 0 -9 5 5 Tm [(c) -20 (d)] TJ ET\n"
        b"BT /F2 3 Tf 0 2 -2 0 0 0 Tm <0041> Tj ET"
    )
    assert stream_font_sizes(stream) == pytest.approx([7.0, 9.0, 6.0])
