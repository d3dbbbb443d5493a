"""preempt: when should a robot give up on a failing attempt?

A reproduction and library of Watson & Correll, "Optimal decision making in robotic
assembly and other trial-and-error tasks": the makespan model of a retry loop with and
without a failure predictor, the predictor itself, and the pipeline that checks both
against the public bearing-insertion dataset.
"""

__version__ = "0.1.0"
