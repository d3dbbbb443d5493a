"""A tiny Hydra app for tests/test_ray_launcher.py, on the project's conf/ (so that
`hydra/launcher=ray` is the project's own launcher config, as for the training sweeps).

Each job draws `+episodes` reactive episodes (geometric attempts with success probability
`+p_success`, seeded by `seed`), and writes result.json in its folder: the Monte Carlo
makespan beside Eq. 9's closed form, and its parent process (which launcher ran it).

    python tests/ray_launcher_app.py -m seed=0,1,2 +p_success=0.6 +episodes=2000
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import hydra
import numpy as np
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig

from preempt.makespan.formulas import reactive_array
from preempt.paths import CONF_DIR

MTS_S, MTF_S = 32.0, 69.0  # the calculator example of the README


@hydra.main(config_path=str(CONF_DIR), config_name="config", version_base=None)
def main(cfg: DictConfig) -> float:
    """One job: the seeded estimate, written to result.json and returned."""
    p_s, step = float(cfg.p_success), float(cfg.makespan.step_s)
    attempts = np.random.default_rng(int(cfg.seed)).geometric(p_s, size=int(cfg.episodes))
    makespan = step * attempts + MTS_S + (attempts - 1) * MTF_S
    result: dict[str, Any] = {
        "seed": int(cfg.seed),
        "monte_carlo_s": float(makespan.mean()),
        "eq9_s": float(reactive_array(p_s, MTS_S, MTF_S, step)),
        "parent": os.getppid(),
    }
    out = Path(HydraConfig.get().runtime.output_dir)
    (out / "result.json").write_text(json.dumps(result, sort_keys=True))
    return result["monte_carlo_s"]


if __name__ == "__main__":
    main()
