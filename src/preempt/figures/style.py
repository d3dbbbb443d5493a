"""The look shared by every paper figure: palette, fonts, edge styles, atomic saving.

Why one module: a policy must have the same colour in every figure (reactive orange,
preemptive blue, ... from the Okabe-Ito colour-blind-safe palette), and the Markov-chain
path styles must match the paper's captions (success green long-dashed, failure red
short-dashed, negative classification orange dot-dash). All of it comes from the
`figures` config group (`conf/figures/default.yaml`), so a figure never hard-codes a
colour; `Style.from_params` reads it, `Style()` is the same defaults for tests.
"""

from __future__ import annotations

import json
import logging
import os
import re
import shutil
import subprocess
import sys
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import matplotlib

# Figures are files, never windows: Agg is safe on headless machines. A backend already
# chosen (Jupyter sets MPLBACKEND to its inline backend; pyplot already imported) is kept.
if not os.environ.get("MPLBACKEND") and "matplotlib.pyplot" not in sys.modules:
    matplotlib.use("Agg")

import matplotlib.pyplot as plt
from matplotlib.figure import Figure

from preempt.errors import UserError
from preempt.io import atomic_path

log = logging.getLogger(__name__)
# matplotlib's PDF backend subsets fonts through fontTools, which logs every table at INFO
logging.getLogger("fontTools").setLevel(logging.WARNING)

FORMATS = ("png", "pdf", "svg")

#: Print widths (in) of a two-column robotics paper (IEEE: 3.5 in column, 7.16 in page):
#: every figure is drawn at one of them, so its fonts are the sizes that get printed.
SINGLE_COLUMN_IN = 3.5
DOUBLE_COLUMN_IN = 7.2
PRINT_WIDTHS = {"single": SINGLE_COLUMN_IN, "double": DOUBLE_COLUMN_IN}
#: The smallest text (pt) a figure may carry at its print width (tests/figures/test_print_size).
MIN_FONT_PT = 7.0
#: The tallest a figure may print (in): a page's text block less room for the caption.
MAX_HEIGHT_IN = 9.0
#: Text with a subscript is set at this size: mathtext draws subscripts at 70 %, so they
#: print at MIN_FONT_PT.
SUBSCRIPT_TEXT_PT = MIN_FONT_PT / 0.7


def subscripted(symbol: str, index: str) -> str:
    """`symbol` with `index` as a real subscript (mathtext): 'P', 'NCF' -> P with NCF below;
    set the text at SUBSCRIPT_TEXT_PT so the subscript prints at MIN_FONT_PT."""
    return rf"${symbol}_{{\mathrm{{{index}}}}}$"


#: Okabe & Ito (2008), the colour-blind-safe qualitative palette.
OKABE_ITO = {
    "orange": "#E69F00",
    "sky_blue": "#56B4E9",
    "bluish_green": "#009E73",
    "yellow": "#F0E442",
    "blue": "#0072B2",
    "vermillion": "#D55E00",
    "reddish_purple": "#CC79A7",
    "black": "#000000",
}

DEFAULT_PALETTE = {
    "reactive": OKABE_ITO["orange"],
    "preemptive": OKABE_ITO["blue"],
    "oracle": OKABE_ITO["bluish_green"],
    "ours": OKABE_ITO["reddish_purple"],
    "neutral": "#999999",
}
DEFAULT_EDGES = {
    "success": OKABE_ITO["bluish_green"],
    "failure": OKABE_ITO["vermillion"],
    "negative": OKABE_ITO["orange"],
    "catastrophic": OKABE_ITO["black"],
}
DEFAULT_OUTCOMES = {
    "success": OKABE_ITO["bluish_green"],
    "failure": OKABE_ITO["vermillion"],
    "preempted": OKABE_ITO["sky_blue"],
}
#: Graphviz dash pattern per edge kind: long dashes, short dashes, dot-dash (captions).
EDGE_DASH = {
    "success": "dashed",
    "failure": "dashed",
    "negative": "dashed",
    "catastrophic": "bold",
}
#: Graphviz has only solid/dashed/dotted/bold, so the dash lengths are set through
#: `dashes` in SVG/PDF-independent form: we draw the pattern with `style` plus a
#: custom `class`, and emulate the three patterns by pen width and arrowheads. The
#: pattern names are what tests check.
EDGE_PATTERN = {
    "success": "long-dash",
    "failure": "short-dash",
    "negative": "dot-dash",
    "catastrophic": "solid",
}


class FigureInputError(UserError, ValueError):
    """A figure's input is missing or not what the figure expects (names file and fix)."""


def require_inputs(name: str, inputs: Mapping[str, Path], *keys: str) -> None:
    """Refuse a `draw` call lacking any of `keys` among its `--input KEY=PATH` pairs."""
    missing = [k for k in keys if k not in inputs]
    if missing:
        raise FigureInputError(f"{name}: needs --input {' '.join(f'{k}=PATH' for k in missing)}")


def read_json(path: Path, what: str) -> Any:
    """The parsed JSON input `path` (`what` it is, for the message if it cannot be read)."""
    try:
        return json.loads(Path(path).read_text())
    except (OSError, ValueError) as err:
        raise FigureInputError(f"{path}: cannot read {what} ({err}); run its stage") from err


def print_size(width: str, height_in: float) -> tuple[float, float]:
    """(width, height) in inches of a figure printed at `width` (`single` or `double`),
    refused over the height rule."""
    if width not in PRINT_WIDTHS:
        raise ValueError(f"print width {width!r}: one of {sorted(PRINT_WIDTHS)}")
    if height_in > MAX_HEIGHT_IN:
        raise ValueError(f"print height {height_in} in: at most {MAX_HEIGHT_IN} in")
    return PRINT_WIDTHS[width], height_in


@dataclass(frozen=True)
class Style:
    """Colours, fonts and output settings of every figure (config group `figures`)."""

    dpi: int = 200
    formats: tuple[str, ...] = ("png", "pdf")
    font_size: float = 8.0
    palette: Mapping[str, str] = field(default_factory=lambda: dict(DEFAULT_PALETTE))
    edges: Mapping[str, str] = field(default_factory=lambda: dict(DEFAULT_EDGES))
    outcomes: Mapping[str, str] = field(default_factory=lambda: dict(DEFAULT_OUTCOMES))
    histogram_bin_s: float = 20.0

    def __post_init__(self) -> None:
        bad = [f for f in self.formats if f not in FORMATS]
        if bad or not self.formats:
            raise FigureInputError(
                f"figures.formats {list(self.formats)}: each must be one of {FORMATS} "
                "(fix conf/figures/default.yaml)"
            )
        if "png" not in self.formats:
            raise FigureInputError("figures.formats must include png (the figures are checked)")
        for name in ("reactive", "preemptive"):
            if name not in self.palette:
                raise FigureInputError(f"figures.palette lacks a colour for policy {name!r}")

    @classmethod
    def from_params(cls, params: Mapping[str, Any]) -> Style:
        """The style from composed params (`params.yaml`'s `figures` section)."""
        f = params.get("figures")
        if not isinstance(f, Mapping):
            raise FigureInputError("params: no 'figures' section (run `preempt compose_params`)")
        return cls(
            dpi=int(f["dpi"]),
            formats=tuple(f["formats"]),
            font_size=float(f["font_size"]),
            palette={**DEFAULT_PALETTE, **dict(f["palette"])},
            edges={**DEFAULT_EDGES, **dict(f["edges"])},
            outcomes={**DEFAULT_OUTCOMES, **dict(f["outcomes"])},
            histogram_bin_s=float(f["histogram_bin_s"]),
        )

    def policy(self, name: str) -> str:
        """The colour of a policy (reactive, preemptive, oracle, ours); one per policy."""
        if name not in self.palette:
            raise KeyError(f"no colour for policy {name!r}; add it to figures.palette")
        return self.palette[name]

    @property
    def small_font(self) -> float:
        """Tick labels, legends, annotations: one point under the base, never under 7 pt."""
        return max(MIN_FONT_PT, self.font_size - 1)

    @property
    def large_font(self) -> float:
        """Titles and panel letters: one point over the base."""
        return self.font_size + 1

    def print_figure(self, width: str, height_in: float, **kwargs: Any) -> tuple[Figure, Any]:
        """`figure` at a print width (`single` 3.5 in or `double` 7.2 in) and `height_in`.

        Constrained layout keeps labels inside the stated width, so the saved (tight)
        figure is no wider than the column it is printed in and its fonts print as set.
        """
        kwargs.setdefault("layout", "constrained")
        return self.figure(figsize=print_size(width, height_in), **kwargs)

    def print_canvas(self, width: str, height_in: float) -> Figure:
        """An empty figure at a print width and height, for panels laid out by a
        gridspec of its own (constrained layout, as `print_figure`)."""
        plt.rcParams.update(self.rc())
        return plt.figure(figsize=print_size(width, height_in), layout="constrained")

    def rc(self) -> dict[str, Any]:
        """matplotlib rc settings: legible fonts, no top/right spines, light grid."""
        s = self.font_size
        return {
            "font.size": s,
            "axes.titlesize": self.large_font,
            "axes.labelsize": s,
            "xtick.labelsize": self.small_font,
            "ytick.labelsize": self.small_font,
            "legend.fontsize": self.small_font,
            "axes.spines.top": False,
            "axes.spines.right": False,
            "axes.grid": True,
            "grid.alpha": 0.3,
            "savefig.bbox": "tight",
            "savefig.pad_inches": 0.02,  # a tight box stays inside the print width
            "pdf.fonttype": 42,  # embed TrueType: editable text in the PDF
            "svg.fonttype": "none",
        }

    def figure(self, **kwargs: Any) -> tuple[Figure, Any]:
        """`plt.subplots` under this style.

        The rc settings are applied process-wide (not in a context) because labels and
        texts added after the figure is created read them too; the figure commands run
        in their own process, and the notebooks apply the same settings anyway.
        """
        plt.rcParams.update(self.rc())
        return plt.subplots(**kwargs)


def save_figure(fig: Figure, stem: str | Path, style: Style) -> dict[str, Path]:
    """Write `fig` as `<stem>.<fmt>` for each configured format, atomically; close it."""
    stem = Path(stem)
    written: dict[str, Path] = {}
    try:
        with plt.rc_context(style.rc()):
            for fmt in style.formats:
                path = stem.parent / f"{stem.name}.{fmt}"
                with atomic_path(path) as tmp:
                    # metadata without dates keeps PDF/SVG output reproducible
                    meta = {"Creator": "preempt"} if fmt != "png" else {"Software": "preempt"}
                    if fmt == "pdf":
                        meta["CreationDate"] = None  # type: ignore[assignment]
                    if fmt == "svg":
                        meta["Date"] = None  # type: ignore[assignment]
                    fig.savefig(tmp, format=fmt, dpi=style.dpi, metadata=meta)
                written[fmt] = path
    finally:
        plt.close(fig)
    log.info("wrote %s", ", ".join(str(p) for p in written.values()))
    return written


def write_graphviz(dot_text: str, stem: str | Path, style: Style) -> dict[str, Path]:
    """Write DOT text as `<stem>.dot` and render it with Graphviz `dot` to each format."""
    stem = Path(stem)
    written: dict[str, Path] = {}
    dot_path = stem.parent / f"{stem.name}.dot"
    with atomic_path(dot_path) as tmp:
        tmp.write_text(dot_text)
    written["dot"] = dot_path
    exe = shutil.which("dot")
    if exe is None:
        raise FigureInputError(
            "Graphviz 'dot' not found on PATH: install graphviz (apt-get install graphviz)"
        )
    for fmt in style.formats:
        path = stem.parent / f"{stem.name}.{fmt}"
        args = [exe, f"-T{fmt}"] + ([f"-Gdpi={style.dpi}"] if fmt == "png" else [])
        result = subprocess.run(args, input=dot_text.encode(), capture_output=True, check=False)
        if result.returncode != 0:
            raise FigureInputError(f"dot -T{fmt} failed for {stem}: {result.stderr.decode()}")
        data = _fixed_pdf_date(result.stdout) if fmt == "pdf" else result.stdout
        with atomic_path(path) as tmp:
            tmp.write_bytes(data)
        written[fmt] = path
    log.info("wrote %s", ", ".join(str(p) for p in written.values()))
    return written


_PDF_DATE = re.compile(rb"/CreationDate \(D:(\d{14})")


def _fixed_pdf_date(data: bytes) -> bytes:
    """Cairo stamps the render time into a PDF; a fixed date of the same length (so the
    cross-reference offsets stay valid) makes the file reproducible byte for byte."""
    return _PDF_DATE.sub(rb"/CreationDate (D:19700101000000", data)
