"""The disturbance types: tables hold the pointwise values; band-limited noise has its RMS."""

from __future__ import annotations

import numpy as np
import pytest

import dffsm
from dffsm.disturbances import ConstantDisturbance, SinusoidalDisturbance


@pytest.mark.parametrize(
    "dist",
    [
        SinusoidalDisturbance(amplitude=(0.1, 0.2), omega=(0.5, 3.0), phase=(0.0, 1.0)),
        ConstantDisturbance((0.1, -0.2)),
        dffsm.disturbances.BandLimitedDisturbance(rms=(0.1, 0.3), cutoff=2.0, n=2, seed=5),
    ],
)
def test_tabulated_disturbances_match_pointwise(dist):
    times = np.linspace(0.0, 7.0, 301)
    many = dist.evaluate_many(times)
    for k in (0, 17, 300):
        np.testing.assert_allclose(many[k], dist.evaluate(float(times[k])), rtol=0, atol=1e-14)


def test_band_limited_disturbance_has_its_rms_and_seed():
    d = dffsm.disturbances.BandLimitedDisturbance(rms=(0.1, 0.3), cutoff=2.0, n=2, seed=5)
    samples = d.evaluate_many(np.linspace(0.0, 2000.0, 200001))
    np.testing.assert_allclose(np.sqrt((samples**2).mean(axis=0)), [0.1, 0.3], rtol=0.15)
    same = dffsm.disturbances.BandLimitedDisturbance(rms=(0.1, 0.3), cutoff=2.0, n=2, seed=5)
    other = dffsm.disturbances.BandLimitedDisturbance(rms=(0.1, 0.3), cutoff=2.0, n=2, seed=6)
    assert np.array_equal(same.evaluate(1.3), d.evaluate(1.3))
    assert not np.array_equal(other.evaluate(1.3), d.evaluate(1.3))
