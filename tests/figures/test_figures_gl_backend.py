"""The render figures select headless EGL themselves: a plain `dvc repro` (no `make`, no
MUJOCO_GL in the shell) once failed at fig4a_setup because its module imported MuJoCo,
which picks its GL backend on first import, before anything had chosen one."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

pytestmark = pytest.mark.slow  # integration: a Python per render module (MuJoCo import)


@pytest.mark.parametrize("module", ["preempt.figures.setup", "preempt.figures.sim_view"])
def test_a_render_figure_module_picks_egl_without_mujoco_gl(module: str) -> None:
    env = {k: v for k, v in os.environ.items() if k != "MUJOCO_GL"}
    code = f"import {module}, mujoco; print(mujoco.GLContext.__module__)"
    out = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True
    )
    assert out.stdout.strip() == "mujoco.egl"
