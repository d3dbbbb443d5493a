"""Window classifiers of the F/T stream: the paper's dilated FCN and its rivals.

Every torch model is a `WindowClassifier`: logits for (N, 6, window) windows, column 0 =
success, 1 = failure; `forward_stream` gives every stride-1 window of a whole attempt.
"""

from preempt.models.base import FAILURE, SUCCESS, WindowClassifier
from preempt.models.fcn import DilatedFCN

__all__ = ["FAILURE", "SUCCESS", "DilatedFCN", "WindowClassifier", "count_parameters"]


def count_parameters(model: object) -> int:
    """Trainable parameters of a torch module (0 for non-torch models such as MiniRocket)."""
    params = getattr(model, "parameters", None)
    if params is None:
        return 0
    return sum(p.numel() for p in params() if p.requires_grad)
