"""Preemptive Behavior Trees (the paper's Fig. 4C) on py_trees, robot-agnostic.

`robot` defines the interfaces (a robot with non-blocking motions and a clock; a
streaming classifier), `tree` builds the twist-insert PBT, `runner` ticks it at 50 Hz of
robot time into an `AttemptRecord`, `expression` is the eval-free Expression node,
`fake` a deterministic kinematic robot and a scripted classifier, `render` draws the tree.
"""

from __future__ import annotations

from preempt.bt.expression import Expression, ExpressionError, SafeExpression
from preempt.bt.fake import FakeRobot, ScriptedClassifier
from preempt.bt.robot import Classifier, Decision, MotionState, Pose, Robot
from preempt.bt.runner import DEFAULT_PERIOD_S, AttemptRecord, run_attempt, run_tree
from preempt.bt.tree import POLICIES, PreemptiveTree, TwistInsertParams, build_tree

__all__ = [
    "DEFAULT_PERIOD_S",
    "POLICIES",
    "AttemptRecord",
    "Classifier",
    "Decision",
    "Expression",
    "ExpressionError",
    "FakeRobot",
    "MotionState",
    "Pose",
    "PreemptiveTree",
    "Robot",
    "SafeExpression",
    "ScriptedClassifier",
    "TwistInsertParams",
    "build_tree",
    "run_attempt",
    "run_tree",
]
