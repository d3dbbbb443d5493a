"""How an exemplar is chosen: the median of its group, by a stated key.

An example attempt or episode should be typical of what it illustrates, not its most
striking member (the longest attempt, the episode with most retries). Every figure that
shows one picks it here, by one rule: sort the group by `key` (ties by `tiebreak`), take
the lower median (the ((n - 1) // 2)-th row), so the choice is deterministic; the
figure's caption names the group and the key (`rule_text`).
"""

from __future__ import annotations

import pandas as pd

from preempt.figures.style import FigureInputError


def median_row(group: pd.DataFrame, key: str, tiebreak: str) -> pd.Series:
    """The lower-median row of `group` by `key` (ties: smallest `tiebreak`)."""
    if group.empty:
        raise FigureInputError(f"no row to pick an exemplar from (median {key})")
    ordered = group.sort_values([key, tiebreak], kind="stable")
    return ordered.iloc[(len(ordered) - 1) // 2]
