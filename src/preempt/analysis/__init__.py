"""The paper-vs-experiment analyses: what the data say about the paper's numbers.

Experiment statistics, replay, bounds, rule selection, downstream and zoo evaluation,
ablation tables. Each module returns numbers; `preempt.report` writes the sentences.
"""
