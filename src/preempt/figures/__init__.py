"""The paper's figures, one module per figure (`preempt.figures.registry`).

MuJoCo picks its GL backend when first imported, and the render figures import it
directly: headless EGL is chosen here, before any figure module loads, unless the caller
set MUJOCO_GL (a plain `dvc repro` sets none; `preempt.sim` does the same for the sim).
"""

import os

os.environ.setdefault("MUJOCO_GL", "egl")
