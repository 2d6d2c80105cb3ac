"""The thesis's tables 4 and 5 (Bhatt 1984), fig. 19 arm, the published X."""

import numpy as np

from robopt.kinematics import end_effector
from robopt.model import thesis_arm
from robopt.simulate import simulate
from robopt.torque import FourierTorque

from reference import TABLE4, TABLE5, X_ROUNDING, X_THESIS, printed_half_unit


def test_table4_torques_at_printed_times():
    # Table 4: T12, T23, T34 printed to 3 significant digits at times printed to 3.
    # Tolerance: half a unit of each printed digit, plus what the rounding of X
    # (±0.005) and of the printed time (±half unit) can move the torque:
    # |ΔT| ≤ Δa0 + Δa + Δc + t Δb (|a| + |c|) + |dT/dt| Δt.
    model = FourierTorque(X_THESIS, 3)
    t = TABLE4[:, 0]
    T = model(t)
    a0, a, b, c = model.coefficients()
    dt = printed_half_unit(t)
    bound = (printed_half_unit(TABLE4[:, 1:]) + 3 * X_ROUNDING
             + t[:, None] * X_ROUNDING * (np.abs(a[:, 0]) + np.abs(c[:, 0]))
             + np.abs(model.derivative(t)) * dt[:, None])
    err = np.abs(T - TABLE4[:, 1:])
    assert np.all(err <= bound), (err / bound).max()


def test_table5_generated_points_resimulated():
    # Table 5's generated points (XPG, YPG) at its printed times, re-simulated
    # from rest at θ = 0 with the published, rounded X.
    # Tolerance 0.05 ft, justified: perturbing X within its rounding (±0.005,
    # 300 random corners) moves these points by at most 0.0062 ft (measured);
    # the rest is the thesis's own simulation, which the table shows is not
    # exactly ours: it prints the generated start as 3.5000 where the fig. 19
    # arm at θ = 0 is at 3.503.  SPEC §6 expects "a few hundredths of a foot".
    # The last row (t = 0.3567) is excluded: the thesis prints the generated end
    # equal to the desired (3.5, 0), the point where its arc-length matching
    # stops, not a simulated position at that time.
    rows = TABLE5[:-1]
    arm = thesis_arm()
    sim = simulate(arm, FourierTorque(X_THESIS, 3), at=rows[:, 0])
    p = end_effector(arm, sim.theta)
    err = np.hypot(p[:, 0] - rows[:, 2], p[:, 1] - rows[:, 4])
    assert err.max() < 0.05, err.max()
    # the first matched points agree to the printed digits' scale
    assert err[1] < 0.005
