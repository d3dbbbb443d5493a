"""What a notebook shows first when its store is synthetic: a box, and how to get the real one.

`preempt.figures.sources.load_store` falls back to a small synthetic store on a clone
without the pipeline's `data/store` (no DVC cache, nothing pulled or reproduced), and
its plots look real; this banner says so where a reader looks first, with the command
that gets the real data. It is a MIME bundle (HTML, and a plain-text box for consoles)
for IPython's `display(bundle, raw=True)`, so the library needs no IPython.
"""

from __future__ import annotations

import html

from preempt.figures.sources import SYNTHETIC_ENV, SYNTHETIC_LABELS, project_file, use_synthetic

HEADLINE = "SYNTHETIC DATA"
#: the commands that get the real store (the dataset from GitHub, or from a local mirror)
REAL_DATA = (
    "source .venv/bin/activate && dvc repro preprocess",
    "PREEMPT_DATA_MIRROR=/path/to/mirror dvc repro preprocess   # offline",
    "make repro   # or the whole pipeline",
)


def synthetic_banner() -> dict[str, str] | None:
    """The banner if `load_store` will fall back to the synthetic store, else None.

    Shown before the store is built, so that it comes before the build's progress bar.
    """
    if project_file("data/store") is not None:  # load_store's own test
        return None
    n_attempts = sum(map(len, SYNTHETIC_LABELS.values()))
    why = f"{SYNTHETIC_ENV}=1 is set" if use_synthetic() else "this clone has no data/store"
    lines = [
        f"{HEADLINE}: {why}.",
        f"This notebook shows a {n_attempts}-attempt synthetic store (preempt.data.synthetic),",
        "not the experiment. Get the real data (in the project folder), then rerun:",
        *(f"    {command}" for command in REAL_DATA),
    ]
    width = max(map(len, lines))
    border = "#" * (width + 4)
    text = "\n".join([border, *(f"# {line.ljust(width)} #" for line in lines), border])
    commands = "<br>".join(f"<code>{html.escape(c)}</code>" for c in REAL_DATA)
    page = (
        '<div style="border: 3px solid #b3261e; background: #fdecea; color: #000; '
        'padding: 0.6em 1em; font-size: 1.15em">'
        f"<b>{HEADLINE}</b>: {html.escape(why)}. This notebook shows a "
        f"{n_attempts}-attempt synthetic store (<code>preempt.data.synthetic</code>), "
        "not the experiment. Get the real data (in the project folder), then rerun:"
        f"<br>{commands}</div>"
    )
    return {"text/html": page, "text/plain": text}
