"""Fourier fit: recovers a known model (closed-form oracle) and refuses bad input."""

import numpy as np
import pytest

from robopt.errors import InputError
from robopt.fourier_fit import fit_fourier
from robopt.torque import FourierTorque

from reference import X_THESIS


def test_recovers_the_thesis_model_from_its_samples():
    # Sampled torques of the published X (thesis §8.3) over the lap 0..0.3567 s:
    # the fit is exact up to round-off, so X comes back to 1e-6.
    t = np.linspace(0, 0.3567, 201)
    T = FourierTorque(X_THESIS, 3)(t)
    x = fit_fourier(t, T)
    np.testing.assert_allclose(x, X_THESIS, atol=1e-6)


def test_two_terms_fit_a_two_term_model(rng):
    x_true = np.array([1.0, 3.0, 5.0, -2.0, 0.5, 23.0, 1.5])  # one motor, K = 2
    t = np.linspace(0, 2.0, 400)
    T = FourierTorque(tuple(x_true), 1)(t)
    x = fit_fourier(t, T, terms=2)
    np.testing.assert_allclose(FourierTorque(tuple(x), 1)(t), T, atol=1e-7)


def test_bad_input():
    with pytest.raises(InputError):
        fit_fourier(np.linspace(0, 1, 5), np.zeros((5, 3)))
    with pytest.raises(InputError):
        fit_fourier(np.linspace(0, 1, 50), np.full((50, 3), np.nan))


def test_frequency_scan_matches_one_lstsq_per_grid_frequency(rng):
    # The batched scan (projected normal equations) picks the same grid frequency as
    # the direct method: one np.linalg.lstsq fit per candidate (an independent oracle).
    from robopt.fourier_fit import fit_motor
    t = np.linspace(0, 1.3, 300)
    y = 2.0 + 3.0 * np.cos(7.3 * t) - 1.0 * np.sin(19.0 * t) + 0.05 * rng.standard_normal(t.size)
    grid = np.linspace(1.0, 40.0, 157)

    def brute(known):
        def err(g):
            b = known + [g]
            A = np.column_stack([np.ones_like(t)] + [f(bk * t) for bk in b for f in (np.cos, np.sin)])
            c, *_ = np.linalg.lstsq(A, y, rcond=None)
            return float(((A @ c - y) ** 2).sum())
        return min(grid, key=err)
    b1 = brute([])
    b2 = brute([b1])
    p = fit_motor(t, y, terms=2, freq_grid=grid)
    # fit_motor refines the grid picks with least squares; the picks themselves:
    from robopt.fourier_fit import best_frequency
    assert best_frequency(t, y, [], grid) == b1
    assert best_frequency(t, y, [b1], grid) == b2
    # and the refined fit recovers the true frequencies: with noise sigma = 0.05 on
    # N = 300 samples over T = 1.3 s the standard error of a frequency is about
    # sqrt(12) sigma / (A T sqrt(N)) = 0.008 rad/s (A = 1); 0.05 is six of them
    assert sorted(p[[2, 5]]) == pytest.approx([7.3, 19.0], abs=5e-2)
