"""A synthetic result to draw, the figures it gets, and the check that a figure is not blank.

Shared by the figure tests (``playback/test_plots.py``, ``playback/test_figures.py``);
import it after ``pytest.importorskip("matplotlib")``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.image import imread

from dffsm.results import Result

N = 500
EES = ["a_ee", "b_ee"]


def synthetic_result(
    ee_dim: int = 2, n: int = 6, controller: str = "adsc-smdo", rate: float = 2.0, seed: int = 0
) -> Result:
    """Two arms tracking circles with an exponentially decaying error."""
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, 5.0, N)
    n_ee = len(EES)
    m = n_ee * ee_dim
    x_des = np.zeros((N, m))
    for i in range(n_ee):
        c = 0.8 * (1 if i == 0 else -1)
        x_des[:, i * ee_dim] = c + 0.2 * np.cos(2 * np.pi * 0.3 * t)
        x_des[:, i * ee_dim + 1] = 1.0 + 0.2 * np.sin(2 * np.pi * 0.3 * t)
        if ee_dim == 3:
            x_des[:, i * ee_dim + 2] = 0.1 * np.sin(2 * np.pi * 0.2 * t)
    offset = rng.normal(scale=0.05, size=m)
    x = x_des + np.exp(-rate * t)[:, None] * offset[None, :]
    tau = np.sin(np.outer(t, np.arange(1, n + 1))) * np.linspace(1.0, 5.0, n)
    delta = 0.5 * np.cos(np.outer(t, np.arange(1, n + 1)))
    delta_hat = delta * (1 - np.exp(-5.0 * t))[:, None]
    info = {
        "end_effectors": EES,
        "ee_dim": ee_dim,
        "joint_names": [f"{arm}_joint{j}" for arm in ("a", "b") for j in range(n // 2)],
        "transient": 1.0,
        "controller": controller,
        "control_period": float(t[1] - t[0]),
        "wall_time": 0.5,
    }
    q = np.zeros((N, n + 4))  # planar root: x, y, cos yaw, sin yaw, then the joints
    yaw = 0.1 * np.sin(t)
    q[:, 0], q[:, 2], q[:, 3] = 0.01 * t, np.cos(yaw), np.sin(yaw)
    q[:, 4:] = np.sin(np.outer(t, np.arange(1, n + 1)))
    return Result(
        t=t,
        q=q,
        v=np.zeros((N, n + 3)),
        tau=tau,
        x=x,
        x_des=x_des,
        delta=delta,
        delta_hat=delta_hat,
        theta_hat=np.zeros((N, 4)),
        momentum=np.zeros((N, 3)),
        info=info,
    )


def assert_image(path: Path) -> None:
    assert path.is_file()
    img = imread(path)
    assert img.ndim == 3 and img.shape[2] in (3, 4)
    assert img.shape[0] > 100 and img.shape[1] > 100
    assert float(np.var(img[..., :3])) > 1e-3, f"{path.name} looks blank"


FIGURES = ["tracking", "torques", "errors", "observer", "base", "momentum", "joints"]
