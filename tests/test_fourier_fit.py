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
