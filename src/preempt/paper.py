"""The numbers the paper prints, for comparison only: never an input to a computation.

Each entry cites where the number stands in Watson & Correll's text, so a reader can check
the transcription. Results rows take their `paper` column from here.
"""

from __future__ import annotations

#: id -> (value, where it is printed)
PRINTED: dict[str, tuple[float, str]] = {
    "training_failure_rate": (0.436, "Results, classifier training: failures 43.6 %"),
    "reactive_p_fail": (0.498, "Results, validation: p_F = 0.498"),
    "reactive_p_success": (0.502, "Results, validation: p_S = 0.502"),
    "reactive_makespan_mean_s": (101.6, "Results, validation: 101.6 s over 120 episodes"),
    "reactive_makespan_sd_s": (105.5, "Results, validation: sigma = 105.5 s"),
    "preemptive_makespan_mean_s": (83.4, "Results, validation: 83.4 s over 120 episodes"),
    "preemptive_makespan_sd_s": (69.7, "Results, validation: sigma = 69.7 s"),
    "makespan_savings_pct": (18.0, "Results, validation: time savings of about 18 %"),
    "kruskal_wallis_p": (2.24e-4, "Results, validation: p-value of 2.24 x 10^-4"),
    "abstract_reactive_makespan_s": (101.0, "Abstract: makespan reduction from 101 s"),
    "abstract_preemptive_makespan_s": (81.0, "Abstract: ... to 81 s"),
    "episodes_per_experiment": (120.0, "Results and Methods: N = 120 episodes"),
    "mtn_s": (36.26, "Introduction: negative classifications add MTN (36.26 s)"),
    "fcn_parameters": (
        63992.0,
        "not printed in the paper: the authors' released implementation, 63,992 parameters",
    ),
    "sample_period_ms": (20.0, "Methods, early failure identification: dt = 20 ms (50 Hz)"),
    "prediction_start_s": (7.0, "Methods: assessing begins at t = 7.0 s (Fig. 5 caption: 7500 ms)"),
}


def printed(key: str) -> float:
    """The printed value of `key` (KeyError names the missing id)."""
    return PRINTED[key][0]
