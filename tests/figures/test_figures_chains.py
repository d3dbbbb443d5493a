"""The MDP/MJP figures: one DOT edge per chain edge, styled by kind; readable PNGs."""

from __future__ import annotations

import re
from collections.abc import Callable
from pathlib import Path

import pytest
from PIL import Image

from preempt.figures import chains, graph
from preempt.figures.style import Style
from preempt.makespan import chains as mc

EDGE = re.compile(r'^\s*"(?P<src>[^"]+)" -> "(?P<dst>[^"]+)" \[(?P<attrs>.*)\];$', re.M)
MAKESPAN = {
    "operating_point": {
        "p_success": 0.4,
        "mts_s": 30.0,
        "mtf_s": 70.0,
        "mtn_s": 20.0,
        "joint": {"tp": 0.3, "fn": 0.1, "tn": 0.3, "fp": 0.1, "ncs": 0.1, "ncf": 0.1},
        "predictor_is_placeholder": True,
    }
}


def _edges(dot: str) -> list[tuple[str, str, str]]:
    return [(m["src"], m["dst"], m["attrs"]) for m in EDGE.finditer(dot)]


@pytest.mark.parametrize("name", sorted(chains.FIGURES))
def test_one_dot_edge_per_chain_edge_with_its_style(name: str) -> None:
    policy, view, _ = chains.FIGURES[name]
    spec = chains.spec_for(policy)
    style = Style()
    dot = chains.chain_dot(spec, view, {}, style, chains.alternative_for(policy, view))
    drawn = [e for e in _edges(dot) if "chain_edge=true" in e[2]]
    assert sorted((s, d) for s, d, _ in drawn) == sorted((e.src, e.dst) for e in spec.edges)
    for (src, dst, attrs), edge in zip(drawn, spec.edges, strict=True):
        assert (src, dst) == (edge.src, edge.dst)
        assert f'kind="{edge.kind.value}"' in attrs
        assert f'color="{style.edges[edge.kind.value]}"' in attrs
        assert f'class="{chains.PATTERN[edge.kind]}"' in attrs
    loops = [e for e in _edges(dot) if 'kind="dwell"' in e[2]]
    if view == "mdp":
        assert loops == []
    else:  # one stay self-loop per outcome state with a dwell time (not Run)
        assert sorted(s for s, d, _ in loops) == sorted(
            s.name for s in spec.transient if s.name != "Run"
        )
        assert all(s == d for s, d, _ in loops)


def test_paper_caption_styles() -> None:
    assert chains.PATTERN[mc.EdgeKind.SUCCESS] == "long-dash"
    assert chains.PATTERN[mc.EdgeKind.FAILURE] == "short-dash"
    assert chains.PATTERN[mc.EdgeKind.NEGATIVE] == "dot-dash"
    long_on = chains.DASHES[mc.EdgeKind.SUCCESS][0]
    assert long_on > chains.DASHES[mc.EdgeKind.FAILURE][0]  # long vs short dashes
    assert len(chains.DASHES[mc.EdgeKind.NEGATIVE]) == 4  # dash, gap, dot, gap
    style = Style()
    assert style.edges["success"] != style.edges["failure"] != style.edges["negative"]


def test_numbers_only_where_measured() -> None:
    values = chains.chain_values(MAKESPAN)
    assert values["p_S"] == pytest.approx(0.4) and values["p_F"] == pytest.approx(0.6)
    assert "MTN" not in values and "p_TP" not in values  # placeholder predictor: symbols only
    measured = {**MAKESPAN["operating_point"], "predictor_is_placeholder": False}
    values = chains.chain_values({"operating_point": measured})
    assert values["MTN"] == 20.0 and values["p_TP"] == pytest.approx(0.3)
    dot = chains.chain_dot(mc.reactive_chain(), "mjp", chains.chain_values(MAKESPAN), Style())
    assert "p_S = 0.400" in dot and "1/MTF = 0.014" in dot and "1 - 1/MTS = 0.967" in dot


def test_mdp_cost_labels_name_the_path_cost() -> None:
    edges = chains.drawn_edges(mc.preemptive_chain(), "mdp", {})
    cost = {(e.src, e.dst): e.label for e in edges}
    assert cost[("TP", "Done")] == "+MTS"
    assert cost[("TN", "Run")] == "+MTN" and cost[("FN", "Run")] == "+MTN"
    assert cost[("FP", "Run")] == "+MTF" and cost[("Run", "TP")] == "p_TP"


def test_mdp_2b_offers_abort_or_continue_at_a_negative_classification() -> None:
    # the paper's MDP "with multiple policy choices": in FN and TN (predicted Neg) the robot
    # aborts (+MTN, the preemptive chain) or continues to the attempt's end (never-abort chain)
    values = chains.chain_values(
        {"operating_point": {**MAKESPAN["operating_point"], "predictor_is_placeholder": False}}
    )
    edges = chains.drawn_edges(
        mc.preemptive_chain(), "mdp", values, chains.alternative_for("preemptive", "mdp")
    )
    acts = {(e.src, e.dst, e.action): e for e in edges if e.action}
    assert sorted(acts) == [
        ("FN", "Done", "continue"),
        ("FN", "Run", "abort"),
        ("TN", "Run", "abort"),
        ("TN", "Run", "continue"),
    ]
    assert acts[("FN", "Run", "abort")].label == "abort: +MTN = 20.0 s"
    assert acts[("FN", "Done", "continue")].label == "continue: +MTS = 30.0 s"
    assert acts[("TN", "Run", "continue")].label == "continue: +MTF = 70.0 s"
    assert acts[("FN", "Run", "abort")].taken and not acts[("FN", "Done", "continue")].taken
    assert not any(e.action for e in chains.drawn_edges(mc.reactive_chain(), "mdp", values))


def test_numbers_have_one_format_per_quantity() -> None:
    values = chains.chain_values(MAKESPAN)
    edges = chains.drawn_edges(mc.reactive_chain(), "mdp", values)
    assert [e.label for e in edges] == [
        "p_S = 0.400",
        "p_F = 0.600",
        "+MTS = 30.0 s",
        "+MTF = 70.0 s",
    ]
    # drawn without subscripts (they would print under 7 pt)
    assert [e.math for e in edges] == [
        "P(S) = 0.400",
        "P(F) = 0.600",
        "+MTS = 30.0 s",
        "+MTF = 70.0 s",
    ]


def test_2a_says_the_paper_swaps_p_s_and_p_f() -> None:
    note = chains.note_for("fig2a_mdp_reactive", {"p_S": 0.498, "p_F": 0.502})
    assert "P(S) = 0.498, P(F) = 0.502" in note  # the data
    assert "swapped: P(S) = 0.502, P(F) = 0.498" in note  # the print


def test_bad_makespan_json_is_named() -> None:
    with pytest.raises(ValueError, match="operating_point"):
        chains.chain_values({"reactive": {}})


@pytest.mark.parametrize("name", sorted(chains.FIGURES))
def test_chain_figure_png(
    name: str, tmp_path: Path, style: Style, readable_png: Callable[[Path], None]
) -> None:
    written = chains.make(name, tmp_path / name, style, MAKESPAN)
    assert set(written) == {"dot", "png"}
    readable_png(written["png"])
    width_in = Image.open(written["png"]).size[0] / style.dpi
    assert width_in <= chains.FIGURES[name][2] + 0.02  # drawn at its print width


def test_labels_lie_on_or_beside_their_edge() -> None:
    # a label Graphviz put away from its (re-routed) edge is moved onto the edge
    pos = "e,100,0 0,0 30,0 70,0 95,0"
    assert graph.label_position(pos, (50.0, 8.0), (20.0, 10.0)) == (50.0, 8.0)  # beside
    x, y = graph.label_position(pos, (50.0, 40.0), (20.0, 10.0))  # far: onto the edge
    assert y == pytest.approx(0.0) and x == pytest.approx(50.0, abs=3.0)


def test_dashes_stretch_to_end_on_a_whole_dash() -> None:
    pattern = chains.DASHES[mc.EdgeKind.SUCCESS]
    for length in (20.0, 37.0, 100.0):
        fitted = graph.fitted_dashes(pattern, length, 1.5)
        period = sum(fitted) * 1.5
        whole = (length + fitted[-1] * 1.5) / period
        assert whole == pytest.approx(round(whole))  # the line ends with a dash's end
        assert 0.6 < fitted[0] / pattern[0] < 1.6  # stretched, not redrawn


def test_the_legend_line_ends_on_a_dash_of_every_pattern() -> None:
    """No stub of a cut dash at the legend line's end (a long dash cut short read as the
    dot-dash of the negative path)."""
    for kind in (mc.EdgeKind.SUCCESS, mc.EdgeKind.FAILURE, mc.EdgeKind.NEGATIVE):
        at, on = 0.0, True
        pattern = [d * 1.5 for d in chains.DASHES[kind]]
        k = 0
        while at + pattern[k % len(pattern)] < chains.LEGEND_HANDLE_PT:
            at, on, k = at + pattern[k % len(pattern)], not on, k + 1
        cut = chains.LEGEND_HANDLE_PT - at  # how much of the last segment is drawn
        assert not on or cut < 0.3 or cut > 0.95 * pattern[k % len(pattern)], kind


def test_run_is_a_tall_bar_in_the_preemptive_chains_only() -> None:
    for policy, view in (("preemptive", "mdp"), ("preemptive", "mjp"), ("reactive", "mdp")):
        spec = chains.spec_for(policy)
        dot = chains.chain_dot(spec, view, {}, Style(), chains.alternative_for(policy, view))
        run = next(line for line in dot.splitlines() if line.strip().startswith('"Run" ['))
        assert ("shape=rect" in run) == (policy == "preemptive"), (policy, view)
    assert "decision 00" not in chains.note_for("fig2a_mdp_reactive", {"p_S": 0.5, "p_F": 0.5})
