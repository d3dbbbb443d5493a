"""The train row: the paper FCN's size counted from the network as the project builds it."""

from __future__ import annotations

from preempt.paper import printed
from preempt.report import SECTIONS, ablation, experiment_stats, train


def test_the_row_counts_the_paper_fcn_on_the_params_window() -> None:
    frag = train.fragment({}, {"data": {"window": 350}})  # reads no metrics
    (row,) = frag.rows
    assert row.id == "fcn_parameters" and row.unit == "count"
    assert row.paper == printed("fcn_parameters") == 63992
    assert isinstance(row.paper, int)  # results.json shows 63992, not 63992.0
    assert row.reproduced == 63992
    assert frag.sections == []


def test_the_count_follows_the_window() -> None:
    # valid convolutions (kernel 4, dilations 4 and 8) leave 264 of 300 samples, pooled
    # by 4 to 66: 400 + 1040 + (66 * 16 * 50 + 50) + 102 parameters
    assert train.paper_fcn_parameters({"data": {"window": 300}}) == 54392


def test_train_and_ablation_follow_experiment_stats_in_the_table() -> None:
    order = list(SECTIONS)
    assert order.index(experiment_stats) < order.index(train) < order.index(ablation)
