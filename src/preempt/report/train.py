"""Results row of stage `train`: the size of the paper's network as this project builds it.

The paper's FCN (conf/model/paper_fcn, on params' `data.window`) is built by
`preempt.models.registry`, as the `train` stage builds it, and its trainable parameters
are counted, whichever model params `model` trains: the row checks the architecture, not
a training run, so it reads no metrics. The paper's number is the authors' released
implementation's (`preempt.paper`).
"""

from __future__ import annotations

from typing import Any

from preempt import config
from preempt.models import count_parameters
from preempt.models.registry import build_net
from preempt.paper import printed
from preempt.report.rows import Fragment, Row


def paper_fcn_parameters(params: dict[str, Any]) -> int:
    """Trainable parameters of conf/model/paper_fcn's network on params' window."""
    window = int(params["data"]["window"])
    paper = config.compose(["model=paper_fcn", f"data.window={window}"])
    return count_parameters(build_net(paper["model"]["net"]))


def fragment(metrics: dict[str, Any], params: dict[str, Any]) -> Fragment:
    """The row `fcn_parameters` (`metrics` is not read: see the module docstring)."""
    return Fragment(
        rows=[
            Row(
                id="fcn_parameters",
                quantity="trainable parameters of the dilated FCN (350 x 6 window)",
                paper=int(printed("fcn_parameters")),
                reproduced=paper_fcn_parameters(params),
                unit="count",
                note="counted from preempt.models.fcn.DilatedFCN built from conf/model/paper_fcn",
            )
        ]
    )
