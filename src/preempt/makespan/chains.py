"""The paper's chains (Fig. 3A reactive, Fig. 3B preemptive) and their variants, as data.

States and edges follow the paper's text and Materials & Methods: an attempt leaves Run
"instantaneously" for one outcome state with its joint per-attempt probability P_X and
dwells there for the outcome's mean time; successes end in Done, everything else returns
to Run. Under a preemptive policy a negative classification (TN or FN) aborts the attempt
after MTN and restarts.

The validity conditions of Eq. 1 (MTN < MTF, MTN < MTS) select a variant:

- MTN >= MTF: a failure manifests before the negative classification, so MTF replaces MTN
  in the TN term (the paper: "MTF is substituted in place of MTN in the appropriate term").
- MTN >= MTS: a success completes before it can be aborted, so FN restarts are averted
  and FN ends in Done after MTS: a different chain.
- both: the predictor changes nothing, and the chain is the reactive one in disguise.
"""

from __future__ import annotations

import sympy as sp

from preempt.makespan.params import PreemptiveParams, ReactiveParams
from preempt.makespan.regime import Regime
from preempt.makespan.regime import regime_of as regime_of  # re-exported
from preempt.makespan.spec import ChainSpec, Edge, EdgeKind, State

# The paper's symbols.
p_S, p_F = sp.symbols("p_S p_F", nonnegative=True)  # noqa: N816 (paper notation)
p_TP, p_FN, p_TN, p_FP, p_NCS, p_NCF = sp.symbols(  # noqa: N816 (paper notation)
    "p_TP p_FN p_TN p_FP p_NCS p_NCF", nonnegative=True
)
MTS, MTF, MTN = sp.symbols("MTS MTF MTN", positive=True)
#: Beyond the paper: probability of an unrecoverable failure per attempt, and its time.
p_C = sp.Symbol("p_C", nonnegative=True)  # noqa: N816 (paper notation)
MTC = sp.Symbol("MTC", positive=True)
#: The discrete-time step (the paper's "1": one second per visit of Run).
STEP = sp.Symbol("h", positive=True)


def reactive_chain() -> ChainSpec:
    """Fig. 3A: Run -> S (p_S, dwell MTS) -> Done; Run -> F (p_F, dwell MTF) -> Run."""
    return ChainSpec(
        name="reactive",
        description="Reactive trial-and-error task (Fig. 3A)",
        states=(
            State("Run", 0, label="Run"),
            State("S", MTS, label="success"),
            State("F", MTF, label="failure"),
            State("Done", absorbing=True, label="Done"),
        ),
        edges=(
            Edge("Run", "S", p_S, EdgeKind.SUCCESS),
            Edge("Run", "F", p_F, EdgeKind.FAILURE),
            Edge("S", "Done", 1, EdgeKind.SUCCESS),
            Edge("F", "Run", 1, EdgeKind.FAILURE),
        ),
    )


def preemptive_chain(regime: Regime = Regime.VALID, catastrophic: bool = False) -> ChainSpec:
    """Fig. 3B under a preemptive policy (abort on a negative classification).

    With `catastrophic=True` (beyond the paper), Run also leads with probability p_C to an
    unrecoverable failure that takes MTC and ends in the absorbing state Broken; the six
    P_X and p_C then form the distribution.
    """
    fn_averted = regime in (Regime.MTN_GE_MTS, Regime.BOTH)
    tn_is_failure = regime in (Regime.MTN_GE_MTF, Regime.BOTH)
    states = [
        State("Run", 0, label="Run"),
        State("TP", MTS, label="true positive"),
        State("FN", MTS if fn_averted else MTN, label="false negative"),
        State("TN", MTF if tn_is_failure else MTN, label="true negative"),
        State("FP", MTF, label="false positive"),
        State("NCS", MTS, label="non-classified success"),
        State("NCF", MTF, label="non-classified failure"),
        State("Done", absorbing=True, label="Done"),
    ]
    fn_kind = EdgeKind.SUCCESS if fn_averted else EdgeKind.NEGATIVE
    tn_kind = EdgeKind.FAILURE if tn_is_failure else EdgeKind.NEGATIVE
    edges = [
        Edge("Run", "TP", p_TP, EdgeKind.SUCCESS),
        Edge("Run", "FN", p_FN, fn_kind),
        Edge("Run", "TN", p_TN, tn_kind),
        Edge("Run", "FP", p_FP, EdgeKind.FAILURE),
        Edge("Run", "NCS", p_NCS, EdgeKind.SUCCESS),
        Edge("Run", "NCF", p_NCF, EdgeKind.FAILURE),
        Edge("TP", "Done", 1, EdgeKind.SUCCESS),
        Edge("FN", "Done" if fn_averted else "Run", 1, fn_kind),
        Edge("TN", "Run", 1, tn_kind),
        Edge("FP", "Run", 1, EdgeKind.FAILURE),
        Edge("NCS", "Done", 1, EdgeKind.SUCCESS),
        Edge("NCF", "Run", 1, EdgeKind.FAILURE),
    ]
    name = f"preemptive[{regime.value}]"
    if catastrophic:
        states.insert(-1, State("C", MTC, label="unrecoverable failure"))
        states.append(State("Broken", absorbing=True, label="Broken"))
        edges += [
            Edge("Run", "C", p_C, EdgeKind.CATASTROPHIC),
            Edge("C", "Broken", 1, EdgeKind.CATASTROPHIC),
        ]
        name += "+catastrophic"
    return ChainSpec(
        name=name,
        description=f"Preemptive trial-and-error task (Fig. 3B), regime {regime.value}",
        states=tuple(states),
        edges=tuple(edges),
    )


def reactive_values(p: ReactiveParams) -> dict[str, float]:
    """Symbol values of `reactive_chain` for the given inputs."""
    return {"p_S": p.p_success, "p_F": p.p_fail, "MTS": p.mts_s, "MTF": p.mtf_s}


def preemptive_values(p: PreemptiveParams) -> dict[str, float]:
    """Symbol values of `preemptive_chain` for the given inputs."""
    return {
        "p_TP": p.p_tp,
        "p_FN": p.p_fn,
        "p_TN": p.p_tn,
        "p_FP": p.p_fp,
        "p_NCS": p.p_ncs,
        "p_NCF": p.p_ncf,
        "MTS": p.mts_s,
        "MTF": p.mtf_s,
        "MTN": p.mtn_s,
    }


def preemptive_chain_for(p: PreemptiveParams) -> ChainSpec:
    """The numeric preemptive chain that the validity conditions select for `p`."""
    return preemptive_chain(regime_of(p.mts_s, p.mtf_s, p.mtn_s)).subs(preemptive_values(p))
