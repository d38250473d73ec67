"""A user's post-capture controller: joint damping on the held chain (one subclass, one file)."""

from __future__ import annotations

from typing import Any

import numpy as np

from dffsm.detumble import PostCaptureController


class JointDamper(PostCaptureController):
    """``tau = -k dq`` plus the chain's bias: the held target slows as the joints do."""

    def __init__(self, chain: Any, closed: Any, period: float, detumble_time: float,
                 k: float = 5.0) -> None:  # fmt: skip
        super().__init__(chain, closed, period, detumble_time)
        self.k = k
        self.steps = 0

    def step(self, t: float, measurement: Any) -> np.ndarray:
        self.steps += 1
        c = self.chain
        dq = measurement.v[c.nb :]
        s = c.dynamics(measurement.q, dq, c.momentum(measurement.q, measurement.v))
        return np.asarray(s.bias - self.k * (s.M @ dq))

    def events(self) -> dict[str, Any]:
        return {"steps": self.steps, "k": self.k}
