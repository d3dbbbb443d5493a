"""The printed size of a saved figure: its width and its smallest text, read from its PDF.

Why from the file: a figure is judged as printed, so what counts is what `savefig` wrote
(the tight bounding box may grow past `figsize`; Graphviz scales its drawing to `size`),
not what the drawing code asked for. A PDF states both: the page's MediaBox is the
printed size (72 pt to the inch), and every text-showing operator draws at the font
size of its `Tf` scaled by the text matrix (`Tm`) and the current transformation
(`cm`, saved and restored by `q`/`Q`). This reads those operators from the page
contents and Form XObjects; each stream starts at the identity transformation
(matplotlib and Graphviz/cairo draw their text in the page stream).

Every glyph counts, sub- and superscripts too: mathtext draws them at 70 % of the label's
size, so a label with a subscript needs 10 pt to keep them at 7 pt, or plain text (P_NCF).
"""

from __future__ import annotations

import math
import re
import zlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

_MEDIABOX = re.compile(rb"/MediaBox\s*\[\s*([-\d.\s]+)\]")
_STREAM = re.compile(rb"stream\r?\n")
_OBJ = re.compile(rb"(\d+)\s+\d+\s+obj")
_CONTENTS = re.compile(rb"/Contents\s*(\[[^\]]*\]|\d+\s+\d+\s+R)")
_REF = re.compile(rb"(\d+)\s+\d+\s+R")
_FORM = re.compile(rb"/Subtype\s*/Form")
_TOKEN = re.compile(
    rb"""\((?:\\.|[^\\)])*\)           # a literal string (parentheses escaped)
       |<[0-9A-Fa-f\s]*>              # a hex string
       |/[^\s/\[\]()<>{}%]+           # a name
       |[-+]?(?:\d+\.?\d*|\.\d+)      # a number
       |[A-Za-z'"*]+                  # an operator""",
    re.X | re.S,
)
_NUMBER = re.compile(rb"[-+]?(?:\d+\.?\d*|\.\d+)")
_SHOW = {b"Tj", b"TJ", b"'", b'"'}


@dataclass(frozen=True)
class PrintSize:
    """A saved figure as printed: page size (in) and its smallest text (pt; None: no text)."""

    width_in: float
    height_in: float
    min_font_pt: float | None


def _matrix(ops: list[bytes]) -> np.ndarray:
    """The 3x3 matrix of a PDF `a b c d e f` operand list (row-vector convention)."""
    a, b, c, d, e, f = (float(x) for x in ops[-6:])
    return np.array([[a, b, 0.0], [c, d, 0.0], [e, f, 1.0]])


def _scale(m: np.ndarray) -> float:
    """The length scale of a transformation: sqrt |det| of its linear part."""
    return math.sqrt(abs(float(np.linalg.det(m[:2, :2]))))


def stream_font_sizes(content: bytes) -> list[float]:
    """The printed size (pt) of every text-showing operator in one content stream."""
    ctm, stack, tm = np.eye(3), [], np.eye(3)
    font, ops, sizes = 0.0, [], []
    for token in _TOKEN.findall(content):
        if token[:1] in b"(</" or _NUMBER.fullmatch(token):
            ops.append(token)
            continue
        if token == b"q":
            stack.append(ctm)
        elif token == b"Q" and stack:
            ctm = stack.pop()
        elif token == b"cm" and len(ops) >= 6:
            ctm = _matrix(ops) @ ctm
        elif token == b"BT":
            tm = np.eye(3)
        elif token == b"Tm" and len(ops) >= 6:
            tm = _matrix(ops)
        elif token == b"Tf" and ops:
            font = float(ops[-1])
        elif token in _SHOW:
            sizes.append(abs(font) * _scale(tm @ ctm))
        ops = []
    return sizes


def _content_streams(data: bytes) -> list[bytes]:
    """The decoded page contents and Form XObjects (where text is drawn): the streams a
    page's `/Contents` names or whose dictionary says `/Subtype /Form`; font programs
    and images are skipped."""
    objects: dict[bytes, tuple[bytes, bytes]] = {}
    for obj in data.split(b"endobj"):
        number, start = _OBJ.search(obj), _STREAM.search(obj)
        if number is not None and start is not None:
            body = obj[start.end() : obj.rfind(b"endstream")]
            objects[number.group(1)] = (obj[: start.start()], body)
    wanted = {n for refs in _CONTENTS.findall(data) for n in _REF.findall(refs)}
    out = []
    for number, (head, body) in objects.items():
        if number not in wanted and not _FORM.search(head):
            continue
        if b"/FlateDecode" in head:
            out.append(zlib.decompressobj().decompress(body))
        elif b"/Filter" not in head:
            out.append(body)
    return out


def measure_pdf(path: Path) -> PrintSize:
    """The printed size of a one-page PDF: its MediaBox and its smallest drawn text."""
    data = Path(path).read_bytes()
    box = _MEDIABOX.search(data)
    if box is None:
        raise ValueError(f"{path}: no /MediaBox (not a PDF page)")
    x0, y0, x1, y1 = (float(v) for v in box.group(1).split())
    sizes = [s for stream in _content_streams(data) for s in stream_font_sizes(stream)]
    return PrintSize(
        width_in=(x1 - x0) / 72.0,
        height_in=(y1 - y0) / 72.0,
        min_font_pt=min(sizes) if sizes else None,
    )


def print_problems(
    size: PrintSize, width_in: float, min_font_pt: float, max_height_in: float = math.inf
) -> list[str]:
    """What keeps a saved figure from printing at `width_in`, at most `max_height_in`
    tall, with text >= `min_font_pt` (empty: it prints as stated). A hundredth of an
    inch/point absorbs rounding."""
    problems = []
    if size.width_in > width_in + 0.01:
        problems.append(f"{size.width_in:.2f} in wide, over its {width_in:.2f} in")
    if size.height_in > max_height_in + 0.01:
        problems.append(f"{size.height_in:.2f} in tall, over {max_height_in:.2f} in")
    if size.min_font_pt is not None and size.min_font_pt < min_font_pt - 0.01:
        problems.append(f"text of {size.min_font_pt:.1f} pt, under {min_font_pt:.0f} pt")
    return problems
