"""The results table's rows and prose, built from the stages' metrics JSON.

Computation modules return numbers; this package turns them into the rows of
`paper_figures/results.json` and the sentences of `results.md`. One module per stage,
each with `fragment(metrics, params) -> Fragment`, where `metrics` maps an input key (the
`KEY` of the report stage's `--input KEY=PATH`) to that file's parsed JSON. `SECTIONS`
lists the modules in the order of the table (experiment statistics, makespan, train,
ablation, detect, zoo, crossfit, extra data, pretraining, sim calibration, sim closed
loop); add a stage's module there.
"""

from __future__ import annotations

from types import ModuleType

from preempt.report import (
    ablation,
    crossfit,
    crossfit_extra,
    crossfit_pretrain,
    detect,
    experiment_stats,
    makespan,
    sim_calibration,
    sim_closed_loop,
    train,
    zoo,
)

#: the builder modules, in the order of the results table
SECTIONS: tuple[ModuleType, ...] = (
    experiment_stats,
    makespan,
    train,
    ablation,
    detect,
    zoo,
    crossfit,
    crossfit_extra,
    crossfit_pretrain,
    sim_calibration,
    sim_closed_loop,
)
