"""Model against experiment: the paper's "not exceeding 3 % error", told apart from the
identity it rests on.

Reads the detect stage's `metrics/detect.json` (input key `detect`), its
`model_vs_experiment` block: each prediction with a bootstrap interval over resampled
episodes, and experiment_stats' measured means with theirs. Every prediction is drawn as
its error against the measured makespan it predicts (%), with the paper's ±3 % band and,
behind each row, the measured mean's own 95 % interval (what n = 120 episodes can
resolve). The rows fall in three groups, by where the prediction's statistics come from:

- **by construction**: the continuous form (no 1 s step) with p, MTS, MTF (and the
  detector's rates, MTN) estimated from the very attempts whose makespan it predicts.
  MTS + MTF · n_F / n_S is the total attempt time over the number of episodes, i.e. the
  measured mean: Eq. 9 on the reactive attempts is exact, Eq. 1 with the authors'
  detector on the preemptive ones is exact up to the samples recorded after each Neg.
  Agreement here validates nothing;
- **the paper's forms, same attempts**: the same statistics in the printed / discrete
  forms (the "1 +" per attempt). Their error is the step, h · E[attempts], plus for the
  printed Eq. 1 its missing P_NCF: the "≤ 3 %" is this row group;
- **out of sample**: statistics from other attempts than those measured, the test a
  model can fail: Eq. 1 with our detector's rates and MTN from the reactive attempts,
  the counterfactual replay of our detector, and the authors' detector's rates with the
  reactive experiment's MTS / MTF, each against the measured preemptive makespan.

Colours: reactive orange (Eq. 9), the authors' detector blue, ours reddish purple
(`Style.policy`); the marker says the form.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from preempt.figures.style import OKABE_ITO, FigureInputError, Style, read_json, save_figure

#: the paper's claim: the model is within 3 % of the measured makespans
CLAIM_PCT = 3.0
CLAIM_COLOUR = OKABE_ITO["yellow"]
MARKERS = {"continuous": "D", "printed": "v", "derived": "o", "replay": "*"}
FORM_LABELS = {
    "continuous": "continuous time",
    "printed": "as printed (1 s step)",
    "derived": "derived, 1 s step",
    "replay": "counterfactual replay",
}
GROUPS = (
    ("identity", "By construction: continuous form, the same attempts"),
    ("paper", "The paper's forms, same attempts: the 1 s step"),
    ("out_of_sample", "Out of sample: statistics from other attempts"),
)


@dataclass(frozen=True)
class Entry:
    """One prediction (s) with its interval, against one measured makespan (s)."""

    group: str
    label: str
    value: float
    ci: tuple[float, float] | None
    form: str
    colour: str  # a policy of `Style.policy`
    measured: float
    measured_ci: tuple[float, float] | None

    @property
    def error_pct(self) -> float:
        return 100.0 * (self.value - self.measured) / self.measured

    def pct(self, seconds: tuple[float, float]) -> tuple[float, float]:
        """An interval (s) as errors against the measured makespan (%)."""
        return (
            100.0 * (seconds[0] - self.measured) / self.measured,
            100.0 * (seconds[1] - self.measured) / self.measured,
        )


def _signed(pct: float) -> str:
    """An error in %, with two decimals where one would round it to 0 (the identities)."""
    if abs(pct) < 0.005:
        return "0.00"
    return f"{pct:+.2f}" if abs(pct) < 0.5 else f"{pct:+.1f}"


def _ci(values: Any) -> tuple[float, float] | None:
    if not values or values[0] is None or values[1] is None:
        return None
    return float(values[0]), float(values[1])


def entries(detect: Mapping[str, Any]) -> list[Entry]:
    """The figure's rows from a detect.json (raises if it has no comparison block)."""
    mve = detect.get("model_vs_experiment")
    if not isinstance(mve, Mapping) or not isinstance(mve.get("measured"), Mapping):
        raise FigureInputError(
            "detect JSON has no model_vs_experiment block with measured makespans: rerun "
            "`dvc repro detect` (it needs a trained model)"
        )
    meas = dict(mve["measured"])
    # without experiment_stats' mean, the reactive one is the attempts' (no interval)
    meas.setdefault("reactive_s", mve.get("measured_reactive_from_attempts_s"))
    reference = {
        pol: (float(meas[f"{pol}_s"]), _ci(meas.get(f"{pol}_ci_s")))
        for pol in ("reactive", "preemptive")
        if meas.get(f"{pol}_s") is not None
    }
    out: list[Entry] = []

    def add(group: str, label: str, block: Any, form: str, colour: str, against: str) -> None:
        if against not in reference or not isinstance(block, Mapping):
            return
        if block.get("value") is None:
            return
        m, m_ci = reference[against]
        value, ci = float(block["value"]), _ci(block.get("ci_s"))
        out.append(Entry(group, label, value, ci, form, colour, m, m_ci))

    eq9, ours, rep = mve.get("eq9") or {}, mve.get("eq1_ours") or {}, mve.get("replay") or {}
    au = mve.get("eq1_authors") or {}
    au_ci = au.get("ci_s") or {}

    def authors(key: str) -> dict[str, Any] | None:
        return None if au.get(key) is None else {"value": au[key], "ci_s": au_ci.get(key)}

    transfer = (au.get("with_reactive_mts_mtf") or {}).get("derived_step1_s")
    add(
        "identity",
        "Eq. 9, reactive attempts",
        eq9.get("derived_step0_s"),
        "continuous",
        "reactive",
        "reactive",
    )
    add(
        "identity",
        "Eq. 1, authors' detector, preemptive",
        authors("derived_step0_s"),
        "continuous",
        "preemptive",
        "preemptive",
    )
    add(
        "paper",
        "Eq. 9 as printed (= derived), reactive",
        eq9.get("printed_s"),
        "printed",
        "reactive",
        "reactive",
    )
    add(
        "paper",
        "Eq. 1 as printed, authors' detector",
        authors("printed_s"),
        "printed",
        "preemptive",
        "preemptive",
    )
    add(
        "paper",
        "Eq. 1 derived, authors' detector",
        authors("derived_step1_s"),
        "derived",
        "preemptive",
        "preemptive",
    )
    add(
        "out_of_sample",
        "Eq. 1 derived, authors' rates, reactive MTS/MTF",
        transfer,
        "derived",
        "preemptive",
        "preemptive",
    )
    add(
        "out_of_sample",
        "Eq. 1 derived, our detector (reactive attempts)",
        ours.get("derived_step1_s"),
        "derived",
        "ours",
        "preemptive",
    )
    add(
        "out_of_sample",
        "Eq. 1 as printed, our detector",
        ours.get("printed_s"),
        "printed",
        "ours",
        "preemptive",
    )
    add(
        "out_of_sample",
        "Eq. 1 continuous, our detector",
        ours.get("derived_step0_s"),
        "continuous",
        "ours",
        "preemptive",
    )
    structure = rep.get("structure")
    if isinstance(structure, Mapping):
        add("out_of_sample", "replay of our detector, real episodes",
            {"value": structure.get("expected_s"), "ci_s": structure.get("ci_s")}, "replay",
            "ours", "preemptive")  # fmt: skip
    return out  # fmt: skip


def make(detect: Mapping[str, Any], out: Path, style: Style) -> dict[str, Path]:
    """Draw every prediction's error against its measurement, grouped by provenance."""
    rows = entries(detect)
    if not rows:
        raise FigureInputError("detect JSON: no prediction to compare with a measured makespan")
    groups = [(key, title) for key, title in GROUPS if any(e.group == key for e in rows)]
    n_lines = len(rows) + len(groups)
    fig, ax = style.print_figure("double", 0.19 * n_lines + 1.05)
    ax.axvspan(-CLAIM_PCT, CLAIM_PCT, color=CLAIM_COLOUR, alpha=0.45, lw=0, zorder=1)
    ax.axvline(0.0, color="black", lw=0.8, zorder=2)
    y, ticks, labels = 0.0, [], []
    for key, title in groups:
        ticks.append(y)
        labels.append(title)
        y += 1.0
        for e in (r for r in rows if r.group == key):
            if e.measured_ci is not None:
                lo, hi = e.pct(e.measured_ci)
                ax.plot((lo, hi), (y, y), color="#dddddd", lw=5.0, solid_capstyle="butt",
                        zorder=0)  # fmt: skip
            colour = style.policy(e.colour)
            if e.ci is not None:
                ax.plot(e.pct(e.ci), (y, y), color=colour, lw=1.2, zorder=3)
            ax.plot(e.error_pct, y, marker=MARKERS[e.form], ms=8 if e.form == "replay" else 5,
                    color=colour, mfc="white" if e.form == "printed" else colour, mew=1.1,
                    ls="none", zorder=4)  # fmt: skip
            ticks.append(y)
            labels.append(f"{e.label}: {e.value:.1f} s ({_signed(e.error_pct)} %)")
            y += 1.0
    ax.set_yticks(ticks, labels)
    for tick, label in zip(ax.get_yticklabels(), labels, strict=True):
        if label in dict(GROUPS).values():
            tick.set_fontweight("bold")
    ax.set_ylim(y - 0.4, -0.6)
    ax.set_xlabel("prediction's error against the measured mean makespan (%)")
    ax.grid(axis="y", visible=False)
    n = int(((detect["model_vs_experiment"].get("bootstrap") or {}).get("confidence", 0.95)) * 100)
    handles = [
        Line2D([], [], marker=MARKERS[f], ls="none", color="#555555",
               mfc="white" if f == "printed" else "#555555", ms=8 if f == "replay" else 5,
               label=FORM_LABELS[f])
        for f in MARKERS
    ]  # fmt: skip
    handles += [
        Patch(color=CLAIM_COLOUR, alpha=0.45, label=f"paper: ≤ {CLAIM_PCT:g} % error"),
        Patch(color="#dddddd", label=f"measured mean's {n} % CI"),
        Line2D([], [], color="#555555", lw=1.2, label=f"prediction's {n} % CI"),
    ]
    fig.legend(handles=handles, loc="outside lower center", ncol=4, frameon=False)
    return save_figure(fig, out, style)


def draw(
    name: str, inputs: Mapping[str, Path], out: Path, style: Style, params: Mapping[str, Any]
) -> dict[str, Path]:
    """`preempt figure fig_model_vs_experiment --input detect=metrics/detect.json`."""
    del name, params
    return make(read_json(inputs["detect"], "the detect metrics"), Path(out), style)
