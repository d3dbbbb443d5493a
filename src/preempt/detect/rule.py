"""The paper's early-failure decision rule, as a pure function over a probability trace.

Materials & Methods, "Early Failure Identification": from the first full window (350
samples = 7 s after first contact) the window ending at every 20 ms step is classified;
"the classifier reaches a conclusion when confidence in either class exceeds 0.90". The
first such step decides: Pos (predicted success) or Neg (predicted failure). No crossing
before the attempt ends is a non-classified attempt (NCS or NCF).

Both detectors (online, offline) and the reconstruction of the authors' recorded
detector call the functions here, so they cannot disagree about the rule itself.

Conventions the paper leaves open, fixed here and configurable in `conf/detect/`:
- ">" (the paper's "exceeds") or ">=" (`inclusive`);
- a step where *both* classes cross (only possible for a threshold <= 0.5 or for traces
  that are not distributions) goes to the larger probability; an exact tie is no
  decision at that step (neither class is more confident), and the search goes on;
- NaN (no output yet, as in the recorded files) never crosses.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

#: decision codes, as `preempt.bt.behaviours.DECISION_CODE` writes them
POS, NEG, NONE = 1, -1, 0
CODE_NAMES: dict[int, str] = {POS: "Pos", NEG: "Neg", NONE: ""}
START_MODES = ("contact", "first_sample")


class DetectConfigError(ValueError):
    """A `detect` parameter is out of range or of the wrong kind."""


@dataclass(frozen=True)
class DecisionRule:
    """What decides, and from where (conf/detect: threshold, inclusive, start, window).

    `start` = "contact": the first window begins at the attempt's first contact (the
    paper); "first_sample": at its first sample. `start_offset_samples` delays the first
    window further (the authors' robot started ~107 samples after our contact index).
    """

    threshold: float = 0.9
    inclusive: bool = False
    window: int = 350
    start: str = "contact"
    start_offset_samples: int = 0

    def __post_init__(self) -> None:
        thr = self.threshold
        if isinstance(thr, bool) or not isinstance(thr, int | float) or not 0 < thr <= 1:
            raise DetectConfigError(f"detect.threshold = {thr!r}: must be a number in (0, 1]")
        if not isinstance(self.inclusive, bool):
            raise DetectConfigError(f"detect.inclusive = {self.inclusive!r}: must be true/false")
        if isinstance(self.window, bool) or not isinstance(self.window, int) or self.window < 1:
            raise DetectConfigError(f"detect.window = {self.window!r}: must be an integer >= 1")
        if self.start not in START_MODES:
            raise DetectConfigError(f"detect.start = {self.start!r}: expected one of {START_MODES}")
        off = self.start_offset_samples
        if isinstance(off, bool) or not isinstance(off, int) or off < 0:
            raise DetectConfigError(
                f"detect.start_offset_samples = {off!r}: must be an integer >= 0 (an online "
                "detector cannot start before the event it waits for)"
            )

    @classmethod
    def from_params(cls, detect: dict[str, Any], window: int | None = None) -> DecisionRule:
        """From params `detect`; `window`, where given, is the network's input (params
        data.window), which detect.window must equal: a rule over windows of another
        length would time decisions the scorer never made."""
        try:
            rule = cls(
                threshold=detect["threshold"],
                inclusive=detect["inclusive"],
                window=int(detect["window"]),
                start=detect["start"],
                start_offset_samples=detect["start_offset_samples"],
            )
        except KeyError as err:
            raise DetectConfigError(
                f"params: missing key 'detect.{err.args[0]}' (conf/detect/paper.yaml has it)"
            ) from err
        if window is not None and rule.window != window:
            raise DetectConfigError(
                f"detect.window = {rule.window}: must equal the network's window ({window})"
            )
        return rule

    def start_index(self, contact_index: int) -> int:
        """First sample of the first window of an attempt, or -1 (no contact found)."""
        if self.start == "first_sample":
            return self.start_offset_samples
        if contact_index < 0:
            return -1
        return contact_index + self.start_offset_samples


def crossing_codes(probs: np.ndarray, threshold: float, inclusive: bool = False) -> np.ndarray:
    """Per step: POS, NEG or NONE under the rule (vectorised; no first-crossing yet)."""
    p = np.asarray(probs, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 2:
        raise ValueError(f"a probability trace is (K, 2) [P(success), P(failure)], got {p.shape}")
    with np.errstate(invalid="ignore"):
        over = p >= threshold if inclusive else p > threshold
    s, f = over[:, 0], over[:, 1]
    pos = s & (~f | (p[:, 0] > p[:, 1]))
    neg = f & (~s | (p[:, 1] > p[:, 0]))
    return pos.astype(np.int8) - neg.astype(np.int8)


def step_code(p_success: float, p_failure: float, threshold: float, inclusive: bool = False) -> int:
    """`crossing_codes` for one step, in plain Python (the online detector's per-sample
    path, where a numpy call costs more than the arithmetic; tests check they agree)."""
    if inclusive:
        s, f = p_success >= threshold, p_failure >= threshold
    else:
        s, f = p_success > threshold, p_failure > threshold
    if s and (not f or p_success > p_failure):
        return POS
    if f and (not s or p_failure > p_success):
        return NEG
    return NONE


def first_crossing(probs: np.ndarray, threshold: float, inclusive: bool = False) -> tuple[int, int]:
    """(step, code) of the first decision in a trace (K, 2); (-1, NONE) if none.

    An empty trace (an attempt shorter than one window) gives (-1, NONE).
    """
    codes = crossing_codes(np.asarray(probs).reshape(-1, 2), threshold, inclusive)
    decided = codes != NONE
    if not decided.any():
        return -1, NONE
    k = int(np.argmax(decided))
    return k, int(codes[k])


def first_crossings(
    probs: np.ndarray, offsets: np.ndarray, threshold: float, inclusive: bool = False
) -> tuple[np.ndarray, np.ndarray]:
    """First decision of every segment of a concatenated trace, without a Python loop.

    Segment j owns rows `offsets[j]:offsets[j+1]` of `probs` (M, 2). Returns (step within
    the segment or -1, code) arrays of length len(offsets) - 1.
    """
    offsets = np.asarray(offsets, dtype=np.int64)
    n_seg = offsets.size - 1
    codes = crossing_codes(np.asarray(probs).reshape(-1, 2), threshold, inclusive)
    if offsets[0] != 0 or offsets[-1] != codes.size or (np.diff(offsets) < 0).any():
        raise ValueError("offsets must rise from 0 to the trace's length")
    step = np.full(n_seg, -1, dtype=np.int64)
    code = np.zeros(n_seg, dtype=np.int8)
    hits = np.flatnonzero(codes != NONE)
    if hits.size:
        seg = np.searchsorted(offsets, hits, side="right") - 1
        segs, first = np.unique(seg, return_index=True)  # hits ascend, so first = earliest
        step[segs] = hits[first] - offsets[segs]
        code[segs] = codes[hits[first]]
    return step, code


def decision_names(codes: np.ndarray) -> np.ndarray:
    """ "Pos" / "Neg" / "" for an array of codes."""
    return np.where(np.asarray(codes) == POS, "Pos", np.where(np.asarray(codes) == NEG, "Neg", ""))
