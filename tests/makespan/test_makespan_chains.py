"""Every closed form against its chain: symbolically (sympy) and numerically (numpy)."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

from preempt.makespan import chains as c
from preempt.makespan import derive, formulas, solver
from preempt.makespan.params import MakespanInputError, PreemptiveParams
from preempt.makespan.spec import ChainSpec, Edge, EdgeKind, State, spec_from_mapping

P_SYMS = [c.p_TP, c.p_FN, c.p_TN, c.p_FP, c.p_NCS, c.p_NCF]


def _closed_form_symbolic(regime: c.Regime, step: sp.Expr) -> sp.Expr:
    """`formulas.preemptive_array`'s algebra per regime, written with sympy symbols."""
    fn_averted = regime in (c.Regime.MTN_GE_MTS, c.Regime.BOTH)
    tn_cost = c.MTF if regime in (c.Regime.MTN_GE_MTF, c.Regime.BOTH) else c.MTN
    fn_cost = c.MTS if fn_averted else c.MTN
    p_succ = c.p_TP + c.p_NCS + (c.p_FN if fn_averted else 0)
    num = (
        step
        + c.MTS * (c.p_TP + c.p_NCS)
        + c.p_FN * fn_cost
        + c.p_TN * tn_cost
        + c.MTF * (c.p_FP + c.p_NCF)
    )
    return num / p_succ


@pytest.mark.parametrize("regime", list(c.Regime))
def test_preemptive_closed_form_equals_chain_symbolically(regime: c.Regime) -> None:
    derived = solver.symbolic_time(c.preemptive_chain(regime), step=c.STEP)
    mine = _closed_form_symbolic(regime, c.STEP)
    # On the simplex (the P_X sum to 1) the two are the same rational function.
    gap = (derived - mine).subs(c.p_TP, 1 - sum(P_SYMS[1:]))
    assert sp.cancel(gap) == 0


def test_continuous_form_is_discrete_with_zero_step() -> None:
    chain = c.preemptive_chain()
    cont = solver.symbolic_time(chain, step=None)
    disc = solver.symbolic_time(chain, step=c.STEP)
    assert sp.cancel(disc.subs(c.STEP, 0) - cont) == 0
    # The step enters once per visit of Run: d t / d h = E[attempts] = 1 / (1 - P(return)).
    visits = sp.diff(disc, c.STEP)
    assert sp.cancel(visits - 1 / (1 - c.p_FN - c.p_TN - c.p_FP - c.p_NCF)) == 0
    # ... and absorption in Done is certain on the simplex.
    p_done = solver.symbolic_absorption(chain, "Done")
    assert sp.cancel(p_done.subs(c.p_TP, 1 - sum(P_SYMS[1:])) - 1) == 0


def test_reactive_chain_equals_eq9_as_printed() -> None:
    cmp = derive.compare_reactive()
    assert cmp.agrees is True
    # The chain's own denominator is 1 - P_F: identical to the printed one.
    assert sp.cancel(cmp.derived.subs(c.STEP, 1) - derive.eq9_symbolic()) == 0


def test_eq1_as_printed_disagrees_by_the_missing_ncf_term() -> None:
    cmp = derive.compare_preemptive()
    assert cmp.agrees is False
    assert cmp.difference is not None and c.p_NCF in cmp.difference.free_symbols
    # With P_NCF = 0 the printed form is right.
    assert sp.cancel(cmp.difference.subs(c.p_NCF, 0)) == 0
    # printed / derived = (P_TP + P_NCS) / (P_TP + P_NCS + P_NCF) on the simplex.
    ratio = (derive.eq1_symbolic() / cmp.derived.subs(c.STEP, 1)).subs(c.p_TP, 1 - sum(P_SYMS[1:]))
    tp = 1 - sum(P_SYMS[1:])
    assert sp.cancel(ratio - (tp + c.p_NCS) / (tp + c.p_NCS + c.p_NCF)) == 0


def test_numeric_solver_matches_formulas(preemptive_params: PreemptiveParams) -> None:
    p = preemptive_params
    sol = solver.solve(c.preemptive_chain_for(p), step_s=1.0)
    assert sol.discrete_s == pytest.approx(formulas.preemptive_makespan(p, 1.0), rel=1e-12)
    assert sol.continuous_s == pytest.approx(formulas.preemptive_makespan(p, 0.0), rel=1e-12)
    assert sol.absorption["Done"] == pytest.approx(1.0)
    assert sol.visits_of("Run") == pytest.approx(1 / (p.p_tp + p.p_ncs))
    # The paper's recipe (self-loops, t = N·1) gives the same number.
    by_steps = solver.solve_discrete_by_steps(c.preemptive_chain_for(p), 1.0)
    assert by_steps == pytest.approx(sol.discrete_s, rel=1e-9)
    # And the printed Eq. 1 is off by the factor the algebra predicts.
    ratio = formulas.eq1_printed_for(p) / sol.discrete_s
    assert ratio == pytest.approx((p.p_tp + p.p_ncs) / (p.p_tp + p.p_ncs + p.p_ncf))


def test_reactive_numeric(reactive_params) -> None:
    p = reactive_params
    sol = solver.solve(c.reactive_chain().subs(c.reactive_values(p)), step_s=0.5)
    assert sol.discrete_s == pytest.approx(formulas.reactive_makespan(p, 0.5))
    assert formulas.eq9_printed_for(p) == pytest.approx(formulas.reactive_makespan(p, 1.0))
    expected = p.mts_s + p.mtf_s * p.p_fail / p.p_success
    assert formulas.reactive_makespan(p, 0.0) == pytest.approx(expected)


@pytest.mark.parametrize(
    ("mtn", "regime"),
    [(20.0, c.Regime.VALID), (45.0, c.Regime.MTN_GE_MTS), (50.0, c.Regime.MTN_GE_MTF)],
)
def test_validity_branches(mtn: float, regime: c.Regime) -> None:
    # MTS = 40 and MTF = 48 for MTN = 45 (>= MTS only); MTS = 55 for MTN = 50 (>= MTF only).
    mts, mtf = (55.0, 48.0) if regime is c.Regime.MTN_GE_MTF else (40.0, 48.0)
    p = PreemptiveParams(0.3, 0.05, 0.25, 0.05, 0.15, 0.2, mts, mtf, mtn)
    assert c.regime_of(mts, mtf, mtn) is regime
    sol = solver.solve(c.preemptive_chain_for(p), 1.0)
    assert formulas.preemptive_makespan(p, 1.0) == pytest.approx(sol.discrete_s)
    if regime is c.Regime.MTN_GE_MTS:
        # FN now ends the episode: P(end per attempt) includes P_FN.
        assert sol.visits_of("Run") == pytest.approx(1 / (0.3 + 0.15 + 0.05))
    if regime is c.Regime.MTN_GE_MTF:
        # TN costs MTF, not MTN: the same as substituting MTN := MTF in that term only.
        tn_as_mtf = (1 + 55 * 0.45 + 50 * 0.05 + 48 * (0.25 + 0.05 + 0.2)) / 0.45
        assert sol.discrete_s == pytest.approx(tn_as_mtf)


def test_both_conditions_fail_gives_reactive() -> None:
    p = PreemptiveParams(0.3, 0.05, 0.25, 0.05, 0.15, 0.2, 40.0, 30.0, 60.0)
    assert c.regime_of(40.0, 30.0, 60.0) is c.Regime.BOTH
    assert formulas.preemptive_makespan(p, 1.0) == pytest.approx(
        formulas.reactive_makespan(p.reactive(), 1.0)
    )


def test_catastrophic_failures_absorption_and_conditional_time() -> None:
    values = {
        "p_TP": 0.3, "p_FN": 0.05, "p_TN": 0.2, "p_FP": 0.05, "p_NCS": 0.15, "p_NCF": 0.2,
        "p_C": 0.05, "MTS": 40.0, "MTF": 50.0, "MTN": 20.0, "MTC": 10.0,
    }  # fmt: skip
    chain = c.preemptive_chain(catastrophic=True)
    num = chain.subs(values)
    sol = solver.solve(num, 0.0)
    p_done = 0.45 / (0.45 + 0.05)
    assert sol.absorption["Done"] == pytest.approx(p_done)
    assert sol.absorption["Broken"] == pytest.approx(1 - p_done)
    sym = solver.symbolic_absorption(chain, "Done")
    assert float(sym.subs({sp.Symbol(k, nonnegative=True): v for k, v in values.items()})) == (
        pytest.approx(p_done)
    )
    # E[makespan | success]: attempts ~ geometric conditioned on ending in success; the
    # failures before it are non-catastrophic failures (mean cost per failed attempt).
    fail_mass = 0.05 + 0.2 + 0.05 + 0.2
    mean_fail = (0.05 * 20 + 0.2 * 20 + 0.05 * 50 + 0.2 * 50) / fail_mass
    q = fail_mass  # per attempt: keep failing non-catastrophically
    expected_fails = q / (1 - q)  # given eventual absorption, failures ~ geometric(1 - q)
    cond = solver.conditional_solution(num, "Done", 0.0)
    assert cond.continuous_s == pytest.approx(expected_fails * mean_fail + 40.0)
    total = solver.conditional_solution(num, "Broken", 0.0)
    mixed = p_done * cond.continuous_s + (1 - p_done) * total.continuous_s
    assert mixed == pytest.approx(sol.continuous_s)


def test_general_graph_from_mapping() -> None:
    raw = {
        "name": "two-stage",
        "states": [
            {"name": "Run"},
            {"name": "Grasp", "dwell_s": 5.0},
            {"name": "Insert", "dwell_s": 20.0},
            {"name": "Done", "absorbing": True},
        ],
        "edges": [
            {"src": "Run", "dst": "Grasp", "prob": 1.0, "kind": "success"},
            {"src": "Grasp", "dst": "Insert", "prob": 0.8, "kind": "success"},
            {"src": "Grasp", "dst": "Run", "prob": 0.2, "kind": "failure"},
            {"src": "Insert", "dst": "Done", "prob": 0.5, "kind": "success"},
            {"src": "Insert", "dst": "Run", "prob": 0.5, "kind": "failure"},
        ],
    }
    spec = spec_from_mapping(raw)
    sol = solver.solve(spec, 1.0)
    attempts = 1 / (0.8 * 0.5)
    assert sol.continuous_s == pytest.approx(attempts * (5 + 0.8 * 20))
    assert sol.discrete_s == pytest.approx(sol.continuous_s + attempts)
    assert solver.solve_discrete_by_steps(spec, 1.0) == pytest.approx(sol.discrete_s)


@pytest.mark.parametrize(
    ("mutate", "message"),
    [
        (lambda r: r["edges"].pop(), "sum to"),
        (lambda r: r["edges"][0].update(prob=float("nan")), "probabilities"),
        (lambda r: r["edges"][0].update(prob="1"), "must be a number"),
        (lambda r: r["states"][1].update(dwell_s=-1.0), "dwell"),
        (lambda r: r["edges"][0].update(dst="Nowhere"), "unknown state"),
        (lambda r: r["edges"][0].update(kind="purple"), "kind"),
        (lambda r: r["states"].append({"name": "Run"}), "duplicate"),
        (lambda r: r["states"].append({"name": "Stuck", "dwell_s": 1.0}), "no outgoing edge"),
        (lambda r: r.pop("edges"), "malformed"),
    ],
)
def test_graph_spec_errors(mutate, message: str) -> None:
    raw = {
        "states": [
            {"name": "Run"},
            {"name": "T", "dwell_s": 3.0},
            {"name": "Done", "absorbing": True},
        ],
        "edges": [
            {"src": "Run", "dst": "T", "prob": 1.0, "kind": "success"},
            {"src": "T", "dst": "Done", "prob": 0.5, "kind": "success"},
            {"src": "T", "dst": "Run", "prob": 0.5, "kind": "failure"},
        ],
    }
    mutate(raw)
    with pytest.raises(MakespanInputError, match=message):
        spec_from_mapping(raw)


def test_never_absorbing_chain_is_an_error() -> None:
    spec = ChainSpec(
        name="loop",
        states=(State("Run"), State("A", 2.0), State("Done", absorbing=True)),
        edges=(
            Edge("Run", "A", 1.0, EdgeKind.FAILURE),
            Edge("A", "Run", 1.0, EdgeKind.FAILURE),
        ),
    )
    with pytest.raises(MakespanInputError, match="singular"):
        solver.solve(spec)


def test_dwell_shorter_than_step_is_an_error(preemptive_params) -> None:
    with pytest.raises(MakespanInputError, match="shorter than the time step"):
        solver.solve(c.preemptive_chain_for(preemptive_params), step_s=100.0)


def test_edge_kinds_follow_the_figure() -> None:
    chain = c.preemptive_chain()
    kinds = {(e.src, e.dst): e.kind for e in chain.edges}
    assert kinds[("TN", "Run")] is EdgeKind.NEGATIVE
    assert kinds[("FN", "Run")] is EdgeKind.NEGATIVE
    assert kinds[("TP", "Done")] is EdgeKind.SUCCESS
    assert kinds[("NCF", "Run")] is EdgeKind.FAILURE
    averted = {(e.src, e.dst): e.kind for e in c.preemptive_chain(c.Regime.MTN_GE_MTS).edges}
    assert averted[("FN", "Done")] is EdgeKind.SUCCESS


def test_array_forms_broadcast() -> None:
    mtn = np.array([10.0, 45.0, 70.0])
    out = formulas.preemptive_array(0.3, 0.05, 0.25, 0.05, 0.15, 0.2, 40.0, 60.0, mtn, 1.0)
    singles = [
        formulas.preemptive_makespan(
            PreemptiveParams(0.3, 0.05, 0.25, 0.05, 0.15, 0.2, 40.0, 60.0, float(m))
        )
        for m in mtn
    ]
    np.testing.assert_allclose(out, singles)


def test_reactive_closed_form_equals_chain_symbolically() -> None:
    derived = solver.symbolic_time(c.reactive_chain(), step=c.STEP).subs(c.p_F, 1 - c.p_S)
    mine = (c.STEP + c.p_S * c.MTS + (1 - c.p_S) * c.MTF) / c.p_S
    assert sp.cancel(derived - mine) == 0
    assert float(mine.subs({c.STEP: 1, c.p_S: 0.5, c.MTS: 40, c.MTF: 60})) == pytest.approx(
        float(formulas.reactive_array(0.5, 40.0, 60.0, 1.0))
    )
