"""The compiled SE(2) and SE(3) integration and chart rates (numerics.lie) against Pinocchio."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from conftest import get_robot

from dffsm.numerics.lie import se2_chart_rate, se2_integrate, se3_chart_rate, se3_integrate


@pytest.fixture(scope="module")
def planar(paper):
    return paper.model


@pytest.mark.parametrize("scale", [0.0, 1e-9, 1e-5, 1e-3, 9.99e-3, 1.001e-2, 0.3, 3.0])
def test_se2_integrate_matches_pinocchio(planar, scale):
    rng = np.random.default_rng(7)
    for _ in range(20):
        q = pin.randomConfiguration(planar, -3 * np.ones(planar.nq), 3 * np.ones(planar.nq))
        xi = scale * rng.standard_normal(planar.nv)
        out = np.empty(planar.nq)
        se2_integrate(q, xi, out)
        np.testing.assert_allclose(out, pin.integrate(planar, q, xi), rtol=0, atol=1e-13)


@pytest.mark.parametrize("scale", [0.0, 1e-9, 1e-5, 1e-3, 9.99e-3, 1.001e-2, 0.3, 3.0])
def test_se2_chart_rate_inverts_pinocchio_dintegrate(planar, scale):
    """``Jr(xi) x = v`` with Pinocchio's ``dIntegrate`` (itself good to ~1e-13 near 1e-3 rad)."""
    rng = np.random.default_rng(8)
    for _ in range(20):
        q = pin.randomConfiguration(planar, -3 * np.ones(planar.nq), 3 * np.ones(planar.nq))
        xi = scale * rng.standard_normal(planar.nv)
        v = rng.standard_normal(planar.nv)
        x = np.empty(planar.nv)
        se2_chart_rate(xi, v, x)
        D = pin.dIntegrate(planar, q, xi, pin.ArgumentPosition.ARG1)
        np.testing.assert_allclose(D @ x, v, rtol=0, atol=2e-12)


def test_se2_chart_rate_is_the_derivative_of_integrate(planar):
    """Independent of Pinocchio's Jacobian: central differences of ``q (+) (xi + e x)``."""
    rng = np.random.default_rng(9)
    q = pin.randomConfiguration(planar, -np.ones(planar.nq), np.ones(planar.nq))
    for scale in (1e-4, 5e-3, 0.5):
        xi = scale * rng.standard_normal(planar.nv)
        v = rng.standard_normal(planar.nv)
        x = np.empty(planar.nv)
        se2_chart_rate(xi, v, x)
        # d/de [ (q (+) xi)^-1 (q (+) (xi + e x)) ] at e = 0 is Jr(xi) x = v
        eps = 1e-6
        plus = pin.integrate(planar, q, xi + eps * x)
        minus = pin.integrate(planar, q, xi - eps * x)
        mid = pin.integrate(planar, q, xi)
        rate = (pin.difference(planar, mid, plus) - pin.difference(planar, mid, minus)) / (2 * eps)
        np.testing.assert_allclose(rate, v, rtol=0, atol=1e-8)


@pytest.fixture(scope="module")
def spatial():
    return get_robot("dual-ur5").model


@pytest.mark.parametrize("scale", [0.0, 1e-9, 1e-5, 1e-3, 1e-2, 0.3, 3.0])
def test_se3_integrate_matches_pinocchio(spatial, scale):
    rng = np.random.default_rng(17)
    for _ in range(20):
        q = pin.randomConfiguration(spatial, -3 * np.ones(spatial.nq), 3 * np.ones(spatial.nq))
        xi = scale * rng.standard_normal(spatial.nv)
        out = np.empty(spatial.nq)
        se3_integrate(q, xi, out)
        np.testing.assert_allclose(out, pin.integrate(spatial, q, xi), rtol=0, atol=1e-14)


@pytest.mark.parametrize("scale", [0.0, 1e-9, 1e-5, 1e-2, 0.3, 1.5])
def test_se3_chart_rate_inverts_pinocchio_dintegrate(spatial, scale):
    """Pinocchio's Jexp6 is itself off by ~2e-11 at 1e-2 rad and ~1e-7 at 1e-3 rad (its series
    switch; the finite-difference test below is the independent check), so 1e-10 here."""
    rng = np.random.default_rng(18)
    for _ in range(20):
        q = pin.randomConfiguration(spatial, -3 * np.ones(spatial.nq), 3 * np.ones(spatial.nq))
        xi = scale * rng.standard_normal(spatial.nv)
        v = rng.standard_normal(spatial.nv)
        x = np.empty(spatial.nv)
        se3_chart_rate(xi, v, x)
        D = pin.dIntegrate(spatial, q, xi, pin.ArgumentPosition.ARG1)
        np.testing.assert_allclose(D @ x, v, rtol=0, atol=1e-10)


@pytest.mark.parametrize("scale", [1e-5, 1e-3, 1e-2, 0.3, 1.5])
def test_se3_chart_rate_is_the_derivative_of_integrate(spatial, scale):
    """Central differences of ``q (+) (xi + e x)``, both sides of the series switch at 1 rad."""
    rng = np.random.default_rng(19)
    q = pin.randomConfiguration(spatial, -np.ones(spatial.nq), np.ones(spatial.nq))
    for _ in range(5):
        xi = scale * rng.standard_normal(spatial.nv)
        v = rng.standard_normal(spatial.nv)
        x = np.empty(spatial.nv)
        se3_chart_rate(xi, v, x)
        eps = 1e-6
        mid = pin.integrate(spatial, q, xi)
        plus = pin.difference(spatial, mid, pin.integrate(spatial, q, xi + eps * x))
        minus = pin.difference(spatial, mid, pin.integrate(spatial, q, xi - eps * x))
        np.testing.assert_allclose((plus - minus) / (2 * eps), v, rtol=0, atol=1e-8)
