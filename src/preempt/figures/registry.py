"""Every paper figure, once: which module draws it, what it reads, what its stage tracks.

This is the one list of figures. `preempt figure NAME` draws from it, dvc.yaml's figure
stages are generated from it (`preempt figure_stages`, decision 0003), and
`paper_figures/README.md` indexes the same names (a test checks all three agree).

A figure's module exposes `draw(name, inputs, out, style, params) -> {format: path}`;
one module may draw several figures (the four chains, the three Fig. 5A-C of ours).
Modules are named here, not imported: `preempt figure` imports only the module of the
figure it draws, so drawing one figure does not import every figure's code (torch,
MuJoCo, the simulator). Each stage's code dependency is the package `src/preempt`
(decision 0041), which covers whatever a figure's module imports.

`inputs` maps each `--input KEY` to the path its stage passes, as dvc.yaml writes it
(`${dataset.store}` is the store of the chosen dataset); every key is required.
`params` are the params keys the figure reads besides `figures` (the look, every
figure's). `graphviz` figures also write `NAME.dot`, their Graphviz source. `width` is
the print width the figure is drawn at (`single` column or `double`, style.PRINT_WIDTHS):
its saved PDF may be no wider, with no text under style.MIN_FONT_PT (test_print_size).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

#: the store of the dataset a pipeline run uses (params `dataset.store`)
STORE = "${dataset.store}"
#: what every figure reads: its look (dpi, formats, palette, ...)
STYLE_PARAMS = "figures"
#: where the figures go: `paper_figures/NAME.{png,pdf}` (and `.dot`)
OUT_DIR = "paper_figures"


@dataclass(frozen=True)
class Figure:
    """One figure's drawing module, inputs (KEY -> path), params and outputs."""

    module: str
    inputs: Mapping[str, str] = field(default_factory=dict)
    params: tuple[str, ...] = ()
    graphviz: bool = False
    width: str = "double"

    @property
    def module_name(self) -> str:
        """The dotted module that draws it."""
        return f"preempt.figures.{self.module}"

    def suffixes(self, formats: tuple[str, ...]) -> tuple[str, ...]:
        """Its files' suffixes: `dot` first for a Graphviz figure, then `figures.formats`."""
        return (("dot",) if self.graphviz else ()) + formats


_CHAIN = Figure("chains", {"makespan": "metrics/makespan.json"}, graphviz=True)
_EPISODES = ("stats.time_source", "stats.sd_ddof", "data.sample_period_s")
_DECISIONS = "metrics/detect_decisions.csv"
_OURS = Figure(
    "our_traces",
    {"store": STORE, "model": "models/train", "decisions": _DECISIONS},
    ("detect", "data.window", "data.sample_period_s", "stats.time_source"),
    width="single",
)
_RENDER = Figure("sequence", params=("sim", "seed"))
#: the settings of a figure's own episode bootstrap (figures.uncertainty.Bootstrap)
_BOOTSTRAP = ("stats.bootstrap_resamples", "stats.confidence", "seed")
#: the zoo models cross-fitted beside paper_fcn (dvc.yaml's crossfit foreach)
_CROSSFIT_OTHERS = ("khanna_fcn", "gru", "transformer", "minirocket")

#: figure name (= its stage, = its files' stem) -> how it is drawn; paper order, then ours
FIGURES: Mapping[str, Figure] = MappingProxyType(
    {
        "fig1_sequence": _RENDER,
        "fig2a_mdp_reactive": _CHAIN,
        "fig2b_mdp_preemptive": _CHAIN,
        "fig2c_timeline": Figure("timeline", {"store": STORE, "decisions": _DECISIONS}, _EPISODES),
        "fig2d_timing_confusion": Figure(
            "timing_confusion", {"detect": "metrics/detect.json", "decisions": _DECISIONS}
        ),
        "fig3a_mjp_reactive": _CHAIN,
        "fig3b_mjp_preemptive": _CHAIN,
        "fig4a_setup": Figure("setup", params=_RENDER.params),
        "fig4b_network": Figure("network", params=("model", "data.window")),
        "fig4c_behavior_tree": Figure("behavior_tree", graphviz=True),
        "fig5a_unclassified": _OURS,
        "fig5b_true_negative": _OURS,
        "fig5c_false_positive": _OURS,
        "fig5abc_detector_traces": Figure(
            "detector_traces", {"store": STORE}, ("data.detector.decision_threshold",)
        ),
        "fig5d_makespan_histogram": Figure(
            "histogram", {"store": STORE, "stats": "metrics/experiment_stats.json"}, _EPISODES
        ),
        "fig6_sweep": Figure(
            "sweep",
            {"sweep": "metrics/makespan_sweep.csv", "stats": "metrics/experiment_stats.json"},
        ),
        "fig_training_curves": Figure(
            "training_curves",
            {"plots": "metrics/train_live/plots/metrics", "train": "metrics/train.json"},
            ("train.monitor",),
        ),
        "fig_ablation": Figure(
            "ablation",
            {
                "summary": "metrics/ablation/summary.json",
                "comparison": "metrics/ablation/comparison.json",
            },
        ),
        "fig_threshold": Figure(
            "threshold",
            {
                "curves": "metrics/zoo_curves.json",
                "zoo": "metrics/zoo.json",
                "stats": "metrics/experiment_stats.json",
                "detect": "metrics/detect.json",
            },
            ("data.sample_period_s",),
        ),
        "fig_day_shift": Figure("day_shift", {"zoo": "metrics/zoo.json"}, width="single"),
        "fig_calibration": Figure(
            "calibration",
            {
                "crossfit": "metrics/crossfit/paper_fcn.json",
                **{f"crossfit_{m}": f"metrics/crossfit/{m}.json" for m in _CROSSFIT_OTHERS},
            },
        ),
        "fig_model_vs_experiment": Figure("model_vs_experiment", {"detect": "metrics/detect.json"}),
        "fig_eq1_erratum": Figure(
            "erratum", {"sweep": "metrics/makespan_sweep.csv"}, width="single"
        ),
        "fig_trajectories": Figure(
            "trajectories", _OURS.inputs, (*_OURS.params, "data.detector.decision_threshold")
        ),
        "fig_adoption_decision": Figure(
            "adoption", {"decisions": "metrics/detect_decisions.csv"}, ("seed",)
        ),
        "fig_sim_calibration": Figure(
            "sim_calibration",
            {"calibration": "metrics/sim/calibration.json", "table": "metrics/sim/calibration.csv"},
            ("sim.lateral_sd",),
        ),
        "fig_sim_closed_loop": Figure(
            "sim_closed_loop",
            {
                "episodes": "metrics/sim/closed_loop_episodes.csv",
                "attempts": "metrics/sim/closed_loop_attempts.csv",
                "metrics": "metrics/sim/closed_loop.json",
            },
            ("detect.threshold", *_BOOTSTRAP),
        ),
    }
)
