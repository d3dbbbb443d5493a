"""The Preemptive Behavior Tree of the paper's Fig. 4C, built on py_trees.

Top level: a parallel of three processes, ticked in this order every tick:

1. *Classification*: reads the F/T sample, feeds it to the classifier; under the
   preemptive policy a "Neg" FAILS it, which fails the parallel: the attempt is
   preempted (the caller restarts). Under the reactive policy it only records.
2. *Insertion* (twist insert, under a robot-clock timeout): move above the hole,
   descend to contact, then a loop of at most N = 6 iterations of
   {Expression "twist sign", Expression "twist angle", loop relief {twist, lift 1 mm},
   push down, condition "At Z"}, the physical actions decorated to always succeed.
   The loop exits on the first "At Z" success, or fails after N failed iterations.
3. *Recording*: logs time, wrench and the classifier output of this tick.

The figure names the processes recording, insertion, classification; py_trees ticks a
parallel's children in order within one tick, so the classifier goes first (its sample
and its output are then this tick's for the recording) and recording last (it logs the
tick's final state, including a preempting "Neg"). Order changes nothing physically:
the world only moves between ticks. The parallel succeeds when the insertion does.

Parameters the paper does not give (twist angle, speeds, forces, heights) are
assumptions in `TwistInsertParams`, chosen for the 36 mm bearing.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Literal

import py_trees
from py_trees.common import ParallelPolicy, Status

from preempt.bt.behaviours import (
    AtZ,
    Classification,
    Loop,
    Recorder,
    Recording,
    RobotAction,
    RobotClockTimeout,
    Twist,
    guarded_move,
    lift,
    move_to,
)
from preempt.bt.expression import Expression
from preempt.bt.robot import Classifier, MotionState, Pose, Robot

__all__ = ["POLICIES", "Policy", "PreemptiveTree", "TwistInsertParams", "build_tree"]

Policy = Literal["preemptive", "reactive"]
POLICIES: tuple[Policy, ...] = ("preemptive", "reactive")

# blackboard keys (relative to the tree's own namespace)
ITERATION, TWIST_SIGN, TWIST_ANGLE, SAMPLE = "iteration", "twist_sign", "twist_angle", "ft_sample"

# The two Expression nodes of each iteration (paper: "calculate the rotation vector of
# the twist for this iteration ... the direction of which alternates each iteration").
SIGN_EXPRESSION = f"1 if ${ITERATION} % 2 == 0 else -1"
# The twist angle (degrees) is written into the expression when the tree is built.
ANGLE_EXPRESSION = f"${TWIST_SIGN} * radians({{twist_deg!r}})"

_namespaces = itertools.count()


@dataclass(frozen=True)
class TwistInsertParams:
    """Geometry and tuning of the twist insert skill (SI units; angles in degrees).

    `hole` is the perceived pose of the tool when the part is fully seated (the caller
    adds perception noise to it); "At Z" compares the tool height with `hole.z`.
    """

    hole: Pose = field(default_factory=lambda: Pose(0.0, 0.0, 0.0))
    approach_height: float = 0.02  # above the hole, before the descent
    approach_speed: float = 0.05
    descend_speed: float = 0.005
    contact_force: float = 5.0  # N; guarded moves stop at this force
    overshoot: float = 0.002  # guarded moves aim this far below the seated height
    twist_deg: float = 15.0
    twist_speed: float = math.radians(30.0)  # rad/s
    lift: float = 0.001  # the paper's 1 mm
    lift_speed: float = 0.005
    push_speed: float = 0.005
    at_z_tolerance: float = 0.0005
    iterations: int = 6  # the paper's N
    timeout_s: float = 120.0  # robot-clock limit on the insertion process

    def __post_init__(self) -> None:
        positive = [
            "approach_height",
            "approach_speed",
            "descend_speed",
            "contact_force",
            "twist_speed",
            "lift",
            "lift_speed",
            "push_speed",
            "at_z_tolerance",
            "timeout_s",
        ]
        for name in positive:
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
                raise ValueError(
                    f"TwistInsertParams.{name} must be a finite number > 0, got {value!r}"
                )
        if self.overshoot < 0:
            raise ValueError(f"TwistInsertParams.overshoot must be >= 0, got {self.overshoot}")
        if not isinstance(self.iterations, int) or self.iterations < 1:
            raise ValueError(
                f"TwistInsertParams.iterations must be an int >= 1, got {self.iterations}"
            )


@dataclass
class PreemptiveTree:
    """A built tree and handles on the nodes the runner reads after each tick."""

    root: py_trees.composites.Parallel
    policy: Policy
    namespace: str
    recorder: Recorder
    classification: Classification
    insertion: RobotClockTimeout
    loop: Loop
    descend: RobotAction
    clock: Callable[[], float]
    #: (robot time, leaf name, "SUCCESS" | "FAILURE") of every leaf that finished
    events: list[tuple[float, str, str]] = field(default_factory=list)
    _closed: bool = False

    def tick(self) -> Status:
        """Tick the whole tree once; log the leaves that finished; return the root's status.

        Each node ticked during a tick is yielded once by py_trees' tick generator, and a
        finished leaf in a memory sequence is not ticked again, so every completion of a
        leaf is logged exactly once.
        """
        if self._closed:
            raise RuntimeError("this tree was closed; build a new one for the next attempt")
        t = self.clock()
        for node in self.root.tick():
            if not node.children and node.status in (Status.SUCCESS, Status.FAILURE):
                self.events.append((t, node.name, node.status.value))
        return self.root.status

    def close(self) -> None:
        """Stop anything still running and remove this tree's blackboard keys/clients."""
        if self._closed:
            return
        if self.root.status is Status.RUNNING:
            self.root.stop(Status.INVALID)
        for node in self.root.iterate():
            for client in node.blackboards:
                client.unregister(clear=True)
        for key in list(py_trees.blackboard.Blackboard.keys()):
            if key.startswith(self.namespace + "/"):
                py_trees.blackboard.Blackboard.unset(key)
        self._closed = True


def build_tree(
    robot: Robot,
    classifier: Classifier,
    params: TwistInsertParams | None = None,
    policy: Policy = "preemptive",
) -> PreemptiveTree:
    """Build the Fig. 4C tree for one attempt (a fresh blackboard namespace each time)."""
    if policy not in POLICIES:
        raise ValueError(f"policy must be one of {POLICIES}, got {policy!r}")
    p = params if params is not None else TwistInsertParams()
    ns = f"/pbt{next(_namespaces)}"
    insertion, loop, descend = _insertion(robot, p, ns)
    classification = Classification(
        "Classification",
        robot,
        classifier,
        preemptive=policy == "preemptive",
        sample_key=SAMPLE,
        namespace=ns,
    )
    recorder = Recorder()
    recording = Recording(
        "Recording",
        robot,
        recorder,
        classification,
        sample_key=SAMPLE,
        iteration_key=ITERATION,
        namespace=ns,
    )
    root = py_trees.composites.Parallel(
        f"Preemptive twist insert ({policy})",
        policy=ParallelPolicy.SuccessOnSelected(children=[insertion], synchronise=False),
        children=[classification, insertion, recording],
    )
    root.setup_with_descendants()
    return PreemptiveTree(
        root=root,
        policy=policy,
        namespace=ns,
        recorder=recorder,
        classification=classification,
        insertion=insertion,
        loop=loop,
        descend=descend,
        clock=robot.now,
    )


def _insertion(
    robot: Robot, p: TwistInsertParams, ns: str
) -> tuple[RobotClockTimeout, Loop, RobotAction]:
    """The insertion branch under its timeout: approach, descend, then the twist loop."""
    seated = p.hole.z
    bottom = seated - p.overshoot
    always = py_trees.decorators.FailureIsSuccess
    above = RobotAction(
        "Move above hole", robot, move_to(p.hole.translated(dz=p.approach_height), p.approach_speed)
    )
    descend = RobotAction(
        "Descend to contact",
        robot,
        guarded_move(bottom, p.descend_speed, p.contact_force),
        accept=(MotionState.CONTACT,),
    )
    relief = py_trees.composites.Sequence(
        "Loop relief",
        memory=True,
        children=[
            always("Always succeed (twist)", Twist("Twist", robot, TWIST_ANGLE, p.twist_speed, ns)),
            always(
                "Always succeed (lift)", RobotAction("Lift 1 mm", robot, lift(p.lift, p.lift_speed))
            ),
        ],
    )
    push = RobotAction(
        "Push down",
        robot,
        guarded_move(bottom, p.push_speed, p.contact_force),
        accept=(MotionState.CONTACT, MotionState.REACHED),
    )
    iteration = py_trees.composites.Sequence(
        "Insertion iteration",
        memory=True,
        children=[
            Expression("Twist sign", SIGN_EXPRESSION, TWIST_SIGN, ns),
            Expression(
                "Twist angle",
                ANGLE_EXPRESSION.format(twist_deg=float(p.twist_deg)),
                TWIST_ANGLE,
                ns,
            ),
            relief,
            always("Always succeed (push)", push),
            AtZ("At Z", robot, seated, p.at_z_tolerance),
        ],
    )
    loop = Loop(f"Loop (N={p.iterations})", iteration, p.iterations, ITERATION, ns)
    twist_insert = py_trees.composites.Sequence(
        "Twist insert", memory=True, children=[above, descend, loop]
    )
    insertion = RobotClockTimeout("Insertion timeout", twist_insert, robot.now, p.timeout_s)
    return insertion, loop, descend
