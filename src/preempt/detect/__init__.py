"""Early failure detection: the paper's decision rule, online and offline detectors.

- `rule`: the first-crossing rule over a probability trace (pure, vectorised);
- `scorer`: a trained window classifier on raw samples (`load_scorer` reads model.pt);
- `incremental`: per-sample updates (the dilated FCN's ring buffers, or a fallback);
- `online`: `OnlineDetector`, the robot's `preempt.bt.robot.Classifier`;
- `offline`: whole attempts, one `forward_stream` pass each, for evaluation;
- `confusion`: TP, FN, TN, FP, NCS, NCF, rates and MTS, MTF, MTN, MTP;
- `recorded`: the authors' recorded detector, reconstructed; agreement with ours.

The paper-against-experiment work built on them (replay, bounds, rule selection, the
zoo) is `preempt.analysis`; stage `detect` is `preempt.stages.detect`.
"""

from preempt.detect.rule import NEG, NONE, POS, DecisionRule, first_crossing, first_crossings

__all__ = ["NEG", "NONE", "POS", "DecisionRule", "first_crossing", "first_crossings"]
