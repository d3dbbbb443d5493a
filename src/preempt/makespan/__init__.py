"""The makespan model of a trial-and-error task, with and without a failure predictor.

Modules, in reading order: `params` (checked inputs), `spec` (a retry graph as data),
`solver` (fundamental matrix, numeric and symbolic), `chains` (the paper's Fig. 3A/3B),
`formulas` (closed forms, printed and derived), `derive` (the symbolic check against
Eq. 9 and Eq. 1), `simulate` (Monte Carlo), `decision` (should we preempt?), `sweep`
(Fig. 6 data), `summary` (every form at one point, as the calculator answers),
`measured` (Eq. 1 from measured rates). The `preempt makespan` command (calculator and
DVC stage) is `preempt.stages.makespan`; the model at the paper's experiment is
`preempt.analysis.makespan_model`.

The everyday API is re-exported here; `spec`, `solver`, `chains`, `derive` import sympy
and are imported from their modules.
"""

from preempt.makespan.formulas import (
    eq1_printed,
    eq9_printed,
    preemptive_makespan,
    reactive_makespan,
)
from preempt.makespan.params import (
    MakespanInputError,
    PredictorRates,
    PreemptiveParams,
    ReactiveParams,
)

__all__ = [
    "MakespanInputError",
    "PredictorRates",
    "PreemptiveParams",
    "ReactiveParams",
    "eq1_printed",
    "eq9_printed",
    "preemptive_makespan",
    "reactive_makespan",
]
