"""Integration: energy, work–energy, the compiled DOP853 against SciPy's."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp, simpson

from robopt.dynamics import forward_dynamics, kinetic_energy, motor_power, potential_energy
from robopt.errors import InputError
from robopt.kinematics import end_effector
from robopt.simulate import simulate, simulate_to_lengths
from robopt.torque import FourierTorque, TabulatedTorque

from conftest import random_arm
from reference import X_THESIS


def test_energy_conserved_with_zero_torque(arm):
    spun = arm.with_(omega0=(3.0, -5.0, 8.0))
    sim = simulate(spun, FourierTorque((0.0,) * 3, 3), t_end=2.0, samples=101, rtol=1e-10)
    E = kinetic_energy(spun, sim.theta, sim.omega)
    # local error per step ~ rtol; over ~10² steps the energy drifts < 1e-8 relative
    assert np.max(np.abs(E / E[0] - 1)) < 1e-8


def test_energy_conserved_in_gravity(rng):
    arm = random_arm(rng, 3, gravity=True)
    sim = simulate(arm.with_(omega0=(1.0, 0.0, -2.0)), FourierTorque((0.0,) * 3, 3), t_end=1.5, samples=51)
    E = kinetic_energy(arm, sim.theta, sim.omega) + potential_energy(arm, sim.theta)
    scale = np.abs(kinetic_energy(arm, sim.theta, sim.omega)).max()
    assert np.max(np.abs(E - E[0])) < 1e-8 * scale


def test_work_energy_theorem(arm):
    # ΔKE = ∫ Σ T_i (ω_i − ω_{i−1}) dt; Simpson on 4001 samples has error ~1e-10 here.
    model = FourierTorque(X_THESIS, 3)
    sim = simulate(arm, model, t_end=0.3567, samples=4001)
    P = motor_power(sim.torque, sim.omega).sum(axis=1)
    work = simpson(P, x=sim.t)
    dKE = kinetic_energy(arm, sim.theta[-1:], sim.omega[-1:])[0]
    assert work == pytest.approx(dKE, rel=1e-7)


def test_matches_scipy_dop853(arm):
    # The compiled integrator is SciPy's DOP853: same answer to the tolerance.
    model = FourierTorque(X_THESIS, 3)
    t = np.linspace(0, 0.3567, 11)
    ours = simulate(arm, model, at=t, rtol=1e-11, atol=1e-13)

    def f(tt, y):
        th, om = y[:3], y[3:]
        return np.concatenate([om, forward_dynamics(arm, th, om, model(tt))[0]])

    ref = solve_ivp(f, (0, t[-1]), np.zeros(6), method="DOP853", t_eval=t, rtol=1e-11, atol=1e-13)
    np.testing.assert_allclose(ours.theta, ref.y[:3].T, atol=1e-8)
    np.testing.assert_allclose(ours.omega, ref.y[3:].T, atol=1e-7)


def test_tabulated_torques_reproduce_the_fourier_motion(arm):
    # A cubic table sampled at 2001 points of a smooth model: spline error ~1e-9 lb*ft.
    f = FourierTorque(X_THESIS, 3)
    tt = np.linspace(0, 0.3567, 2001)
    tab = TabulatedTorque(tuple(tt), tuple(map(tuple, f(tt))), kind="cubic")
    a = simulate(arm, f, t_end=0.3567, samples=11)
    b = simulate(arm, tab, t_end=0.3567, samples=11)
    np.testing.assert_allclose(b.theta, a.theta, atol=1e-7)
    lin = simulate(arm, TabulatedTorque(tuple(tt), tuple(map(tuple, f(tt))), kind="linear"),
                   t_end=0.3567, samples=11)
    np.testing.assert_allclose(lin.theta, a.theta, atol=1e-5)


def test_path_length_sampling_is_consistent(arm):
    model = FourierTorque(X_THESIS, 3)
    full = simulate(arm, model, t_end=0.3567, samples=4001)
    seg = np.linalg.norm(np.diff(end_effector(arm, full.theta), axis=0), axis=1)
    assert full.path_length[-1] == pytest.approx(seg.sum(), rel=1e-5)  # chord sum ≈ arc length
    targets = np.linspace(0, full.path_length[-1], 9)
    sim, ok = simulate_to_lengths(arm, model, targets, t_max=1.0, rtol=1e-10)
    assert ok
    np.testing.assert_allclose(sim.path_length, targets, atol=1e-9)
    np.testing.assert_allclose(sim.t[-1], 0.3567, atol=1e-9)


def test_simulate_to_lengths_reports_short_motion(arm):
    sim, ok = simulate_to_lengths(arm, FourierTorque(X_THESIS, 3), [0.0, 1.0, 1e6], t_max=0.3)
    assert not ok and sim.t.size == 2


def test_bad_tolerance_is_an_input_error(arm):
    with pytest.raises(InputError, match="rtol"):
        simulate(arm, FourierTorque(X_THESIS, 3), t_end=0.1, rtol=0.0)
    with pytest.raises(InputError, match="motors"):
        simulate(arm, FourierTorque((1.0, 2.0), 2), t_end=0.1)
