"""Inverse kinematics: thesis tables 6–7, closed forms, damped least squares.

Reference values are copied from the thesis (Bhatt 1984, ch. 8, tables 6 and
7; transcribed in shared/reference/thesis-tables.json, "table6_newton" and
"table7_line").  The pick & place arm's lengths are not printed; the tables
fit L = (1.5, 1.33, 0.67) ft (SPEC §6, "pickplace_arm_lengths_inferred").
The thesis numbers the links 1–3 (fig. 23) with θ1 held at 0; here the links
are 0-based, so theta[0] = 0 is held and theta[1], theta[2] are solved.
Printed values have 4 significant digits; a value agrees when it is within
half a unit of the last printed digit.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from robopt.errors import ConvergenceError, InfeasibleError, InputError
from robopt.ik import (NLSYS_STEP, IKConvergenceError, IKResult, UnreachableError,
                       analytic_fixed_first, analytic_fixed_last, analytic_result,
                       analytic_two_link, newton_fixed_first, reachable_annulus, solve_ik)
from robopt.model import Arm, Link

PICKPLACE_L = (1.5, 1.33, 0.67)  # SPEC §6: inferred from tables 6–7, ft

# Thesis table 6: target (2.5, 0), θ1 = 0, guess (θ2, θ3) = (−10°, 60°).
# Columns: iteration, θ2 (deg), θ3 (deg), F1, F2 (F = generated − desired).
TABLE6 = [
    (0, -10.00, 60.00, 0.6448, 0.3493),
    (1, -38.65, 112.3, -0.2152, -0.2106),
    (2, -28.60, 105.8, -0.01522, 0.007849),
    (3, -29.31, 103.8, 2.368e-05, -3.655e-04),
    (4, -29.29, 103.8, -6.634e-08, -9.243e-09),
]

# Thesis table 7: the line y = 0, every point from the guess (−10°, 60°)
# (SPEC §6: the heading's "(10, −60)" is a misprint).  (x, θ2, θ3), deg.
TABLE7 = [
    (2.5, -29.29, 103.8), (2.6, -30.16, 94.28), (2.7, -30.16, 85.72),
    (2.8, -29.49, 77.74), (2.9, -28.26, 70.05), (3.0, -26.53, 62.44),
    (3.1, -24.27, 54.66), (3.2, -21.41, 46.43), (3.3, -17.75, 37.25),
]
TABLE7_34 = (3.4, -12.73, 25.93)
TABLE7_35 = (3.5, -0.20, 0.40)  # printed "- .20 & .40": two decimals


def half_unit(value: float, sig: int = 4) -> float:
    """Half a unit of the last digit of ``value`` printed to ``sig`` significant digits."""
    exponent = math.floor(math.log10(abs(value)))
    return 0.5 * 10.0 ** (exponent - sig + 1) * (1 + 1e-9)


def assert_printed(actual: float, printed: float, sig: int = 4):
    assert abs(actual - printed) <= half_unit(printed, sig), (actual, printed)


@pytest.fixture(scope="module")
def table6() -> IKResult:
    return newton_fixed_first(PICKPLACE_L, (2.5, 0.0), first_deg=0.0, guess_deg=(-10.0, 60.0))


def fk(lengths, theta) -> np.ndarray:
    """(N, 2) end effector of absolute angles (N, n) — an independent oracle."""
    L = np.asarray(lengths, dtype=float)
    theta = np.atleast_2d(theta)
    return np.stack([np.cos(theta) @ L, np.sin(theta) @ L], axis=1)


def reachable_points(lengths, rng, count, theta_fixed=None):
    """Targets produced by random angles (so reachable), and those angles."""
    n = len(lengths)
    theta = rng.uniform(-np.pi, np.pi, size=(count, n))
    if theta_fixed is not None:
        for i, t in theta_fixed.items():
            theta[:, i] = t
    return fk(lengths, theta), theta


# --------------------------------------------------------------------------
# Thesis table 6: the Newton–Raphson history
# --------------------------------------------------------------------------

def test_table6_stops_after_four_iterations(table6):
    # Thesis table 6 lists iterations 0..4 and "FINAL ANGLES: θ2 = −29.29, θ3 = 103.8".
    assert table6.converged and len(table6.iterations) == 5
    assert table6.theta[0] == 0.0
    assert_printed(table6.theta_deg[1], -29.29)
    assert_printed(table6.theta_deg[2], 103.8)


@pytest.mark.parametrize("row", TABLE6, ids=lambda r: f"iter{r[0]}")
def test_table6_angles_every_iteration(table6, row):
    # Thesis table 6, column "X(I)'S = ANGLES", every printed iteration.
    k, th2, th3, _, _ = row
    theta_deg, _ = table6.iterations[k]
    assert theta_deg[0] == 0.0
    assert_printed(theta_deg[1], th2)
    assert_printed(theta_deg[2], th3)


@pytest.mark.parametrize("row", TABLE6[:3], ids=lambda r: f"iter{r[0]}")
def test_table6_errors_first_iterations(table6, row):
    # Thesis table 6, column "F(I)'S = ERRORS", iterations 0–2.
    k, _, _, f1, f2 = row
    _, f = table6.iterations[k]
    assert_printed(f[0], f1)
    assert_printed(f[1], f2)


def test_table6_errors_late_iterations_magnitude(table6):
    # Thesis table 6, iterations 3–4: F is there a difference of numbers near
    # 2.5 that agree to 4–8 digits, so its digits depend on the (unprinted)
    # difference-quotient step and on the arithmetic of the 1984 machine.
    # Only the magnitudes are a property of the method: quadratic convergence
    # from |F| ~ 4e-4 to ~ 7e-8.
    f3 = np.max(np.abs(table6.iterations[3][1]))
    f4 = np.max(np.abs(table6.iterations[4][1]))
    assert 1e-4 < f3 < 1e-3
    assert 1e-8 < f4 < 1e-6


def test_table6_late_digits_pin_the_step(table6):
    # The default step NLSYS_STEP = 1e-4 degree (1.745e-6 rad) reproduces even
    # the printed digits of iterations 3–4 (thesis table 6); a step of 1e-6 rad
    # does not, which is why that step is the default.  Not a requirement of
    # the method — evidence for the step the thesis used.
    assert NLSYS_STEP == pytest.approx(math.radians(1e-4))
    for k in (3, 4):
        _, _, _, f1, f2 = TABLE6[k]
        assert_printed(table6.iterations[k][1][0], f1)
        assert_printed(table6.iterations[k][1][1], f2)
    other = newton_fixed_first(PICKPLACE_L, (2.5, 0.0), step=1e-6)
    assert abs(other.iterations[4][1][0] - TABLE6[4][3]) > half_unit(TABLE6[4][3])


def test_table6_iteration1_insensitive_to_small_steps():
    # Thesis table 6, iteration 1 (−38.65, 112.3): every step below ~1e-4 rad
    # reproduces it; a coarse step of 1e-3 rad gives −38.64 and fails.
    for step in (1e-8, 1e-6, 1e-5):
        th = newton_fixed_first(PICKPLACE_L, (2.5, 0.0), step=step).iterations[1][0]
        assert_printed(th[1], -38.65)
        assert_printed(th[2], 112.3)
    coarse = newton_fixed_first(PICKPLACE_L, (2.5, 0.0), step=1e-3).iterations[1][0]
    assert abs(coarse[1] - -38.65) > half_unit(-38.65)


def test_table6_agrees_with_closed_form(table6):
    # Two implementations: Newton (table 6) lands on the elbow = +1 branch.
    exact = analytic_fixed_first(PICKPLACE_L, (2.5, 0.0), 0.0, elbow=1)[0]
    np.testing.assert_allclose(table6.theta, exact, atol=1e-7)


# --------------------------------------------------------------------------
# Thesis table 7: the horizontal line y = 0 from one guess
# --------------------------------------------------------------------------

@pytest.mark.parametrize("x, th2, th3", TABLE7)
def test_table7_rows(x, th2, th3):
    # Thesis table 7, "FINAL ANGLES θ2 & θ3", guess (−10, 60) for every point.
    res = newton_fixed_first(PICKPLACE_L, (x, 0.0), guess_deg=(-10.0, 60.0))
    assert res.converged
    assert_printed(res.theta_deg[1], th2)
    assert_printed(res.theta_deg[2], th3)


def test_table7_row_3_4_is_the_third_iterate():
    # Thesis table 7, (3.4, 0): "−12.73 & 25.93".  The root is (−12.718,
    # 25.914) — printed −12.72, 25.91 — so the thesis stopped one iteration
    # early, at iterate 3 (|F| = 1.0e-4), which does print as −12.73, 25.93.
    # Its stopping rule is not printed and no rule on |F| alone fits every
    # row (at (3.5, 0) it continued past |F| = 1.0e-4), so we check the
    # iterate and that the converged answer is within 0.02° of the printout.
    x, th2, th3 = TABLE7_34
    res = newton_fixed_first(PICKPLACE_L, (x, 0.0), guess_deg=(-10.0, 60.0))
    it3 = res.iterations[3][0]
    assert_printed(it3[1], th2)
    assert_printed(it3[2], th3)
    assert abs(res.theta_deg[1] - th2) < 0.02 and abs(res.theta_deg[2] - th3) < 0.02


def test_table7_stretched_arm_3_5():
    # Thesis table 7, (3.5, 0): "−.20 & .40".  1.5 + 1.33 + 0.67 = 3.5: the
    # target needs the exactly stretched arm, a double root where the Jacobian
    # is singular; Newton still converges, linearly (the angles halve each
    # step).  Decision: expect convergence to within 1° of (0, 0) rather than
    # a singularity error (the Jacobian is singular only *at* the root), and
    # note that iterate 7 is the thesis's printed (−0.20, 0.40).
    res = newton_fixed_first(PICKPLACE_L, (3.5, 0.0), guess_deg=(-10.0, 60.0))
    assert res.converged
    assert np.all(np.abs(res.theta_deg[1:]) < 1.0)
    it7 = res.iterations[7][0]
    assert abs(it7[1] - TABLE7_35[1]) <= 0.005 and abs(it7[2] - TABLE7_35[2]) <= 0.005
    ratios = [res.iterations[k + 1][0][2] / res.iterations[k][0][2] for k in range(4, 9)]
    np.testing.assert_allclose(ratios, 0.5, atol=0.01)


# --------------------------------------------------------------------------
# Newton: failures and other arms
# --------------------------------------------------------------------------

def test_newton_singular_stretched_guess():
    # A stretched guess (links 1 and 2 aligned) has a singular Jacobian.
    with pytest.raises(IKConvergenceError, match="singular Jacobian") as info:
        newton_fixed_first(PICKPLACE_L, (2.5, 0.0), guess_deg=(0.0, 0.0))
    assert isinstance(info.value, ConvergenceError)
    assert not info.value.result.converged
    assert len(info.value.result.iterations) == 1


def test_newton_max_iter_reports_what_was_tried():
    with pytest.raises(IKConvergenceError, match=r"guess \(-10, 60\).*2 iterations") as info:
        newton_fixed_first(PICKPLACE_L, (2.5, 0.0), max_iter=2)
    assert len(info.value.result.iterations) == 3


@pytest.mark.parametrize("target", [(3.6, 0.0), (1.5, 0.1), (-2.0, 0.0), (0.0, 3.0)])
def test_newton_unreachable(target):
    # With θ1 = 0 held the last two links reach distances 0.66..2.0 from (1.5, 0).
    with pytest.raises(UnreachableError, match=r"0\.66 to 2 from \(1\.5, 0\)") as info:
        newton_fixed_first(PICKPLACE_L, target)
    assert isinstance(info.value, InfeasibleError)
    assert f"({target[0]:g}, {target[1]:g})" in str(info.value)


@pytest.mark.parametrize("lengths, first_deg", [((1.0, 0.8), 0.0),
                                                ((1.0, 0.7, 0.6, 0.5), (20.0, -30.0))])
def test_newton_two_and_four_links(lengths, first_deg):
    held = np.radians(np.broadcast_to(first_deg, (len(lengths) - 2,)))
    truth = np.concatenate([held, np.radians([-25.0, 70.0])])
    target = fk(lengths, truth)[0]
    res = newton_fixed_first(lengths, target, first_deg=first_deg, guess_deg=(-10.0, 60.0))
    np.testing.assert_allclose(res.theta, truth, atol=1e-6)
    assert res.free == (len(lengths) - 2, len(lengths) - 1)


def test_newton_round_trip_random():
    rng = np.random.default_rng(6)
    for _ in range(50):
        truth = np.concatenate([[0.0], rng.uniform(-np.pi, np.pi, 2)])
        if abs(math.sin(truth[2] - truth[1])) < 0.2:
            continue  # near-aligned links: Newton converges, but slowly
        target = fk(PICKPLACE_L, truth)[0]
        guess = np.degrees(truth[1:]) + rng.uniform(-10, 10, 2)
        res = newton_fixed_first(PICKPLACE_L, target, guess_deg=guess, tol=1e-10)
        np.testing.assert_allclose(fk(PICKPLACE_L, res.theta)[0], target, atol=1e-10)


def test_newton_bad_inputs():
    with pytest.raises(InputError):
        newton_fixed_first(PICKPLACE_L, (2.5,))
    with pytest.raises(InputError):
        newton_fixed_first(PICKPLACE_L, (2.5, 0.0), guess_deg=(1.0, 2.0, 3.0))
    with pytest.raises(InputError):
        newton_fixed_first((1.0, -1.0, 1.0), (1.0, 0.0))
    with pytest.raises(InputError):
        newton_fixed_first(PICKPLACE_L, (2.5, 0.0), step=0.0)


# --------------------------------------------------------------------------
# Closed forms
# --------------------------------------------------------------------------

@pytest.mark.parametrize("elbow", [1, -1])
def test_two_link_round_trip_both_branches(elbow):
    rng = np.random.default_rng(2)
    l1, l2 = 1.2, 0.7
    targets, _ = reachable_points((l1, l2), rng, 500)
    theta = analytic_two_link(l1, l2, targets, elbow)
    assert theta.shape == (500, 2)
    np.testing.assert_allclose(fk((l1, l2), theta), targets, atol=1e-12)
    rel = np.sin(theta[:, 1] - theta[:, 0])
    assert np.all(elbow * rel >= -1e-12)
    assert np.all(np.abs(theta) <= np.pi)


def test_two_link_single_target_shape_and_known_answer():
    # l1 = l2 = 1, target (1, 1): elbow +1 is (0°, 90°), elbow −1 is (90°, 0°).
    up = np.degrees(analytic_two_link(1, 1, (1, 1), 1))
    down = np.degrees(analytic_two_link(1, 1, (1, 1), -1))
    np.testing.assert_allclose(up, [[0, 90]], atol=1e-12)
    np.testing.assert_allclose(down, [[90, 0]], atol=1e-12)


@pytest.mark.parametrize("elbow", [1, -1])
def test_fixed_first_round_trip(elbow):
    rng = np.random.default_rng(3)
    first = 0.4
    targets, _ = reachable_points(PICKPLACE_L, rng, 300, {0: first})
    theta = analytic_fixed_first(PICKPLACE_L, targets, first, elbow)
    assert theta.shape == (300, 3)
    assert np.all(theta[:, 0] == first)
    np.testing.assert_allclose(fk(PICKPLACE_L, theta), targets, atol=1e-12)
    assert np.all(elbow * np.sin(theta[:, 2] - theta[:, 1]) >= -1e-12)


@pytest.mark.parametrize("elbow", [1, -1])
def test_fixed_last_round_trip(elbow):
    rng = np.random.default_rng(4)
    last = -1.1
    targets, _ = reachable_points(PICKPLACE_L, rng, 300, {2: last})
    theta = analytic_fixed_last(PICKPLACE_L, targets, last, elbow)
    assert theta.shape == (300, 3)
    np.testing.assert_allclose(theta[:, 2], last)
    np.testing.assert_allclose(fk(PICKPLACE_L, theta), targets, atol=1e-12)
    assert np.all(elbow * np.sin(theta[:, 1] - theta[:, 0]) >= -1e-12)


def test_fixed_first_four_links_held_pair():
    L = (1.0, 0.9, 0.8, 0.5)
    rng = np.random.default_rng(5)
    held = (0.2, -0.5)
    targets, _ = reachable_points(L, rng, 100, {0: held[0], 1: held[1]})
    for elbow in (1, -1):
        theta = analytic_fixed_first(L, targets, held, elbow)
        np.testing.assert_allclose(fk(L, theta), targets, atol=1e-12)


def test_analytic_unreachable_names_point_and_range():
    with pytest.raises(UnreachableError, match=r"\(3\.6, 0\.5\).*0\.66 to 2 from \(1\.5, 0\)"):
        analytic_fixed_first(PICKPLACE_L, [(2.5, 0.0), (3.6, 0.5)], 0.0, 1)
    with pytest.raises(UnreachableError, match=r"\(0\.1, 0\).*0\.5 to 1\.9"):
        analytic_two_link(1.2, 0.7, (0.1, 0.0))
    with pytest.raises(UnreachableError, match=r"\(5, 0\)"):
        analytic_fixed_last(PICKPLACE_L, (5.0, 0.0), 0.0, 1)


def test_analytic_stretched_boundary_is_reachable():
    # Thesis table 7's (3.5, 0): exactly on the outer circle, both branches coincide.
    for elbow in (1, -1):
        np.testing.assert_allclose(analytic_fixed_first(PICKPLACE_L, (3.5, 0.0), 0.0, elbow),
                                   [[0.0, 0.0, 0.0]], atol=1e-7)


def test_analytic_bad_elbow():
    with pytest.raises(InputError):
        analytic_two_link(1, 1, (1, 1), 0)


def test_analytic_result_wraps_closed_form():
    res = analytic_result(PICKPLACE_L, (2.5, 0.0), 0.0, 1)
    assert res.method == "analytic" and res.converged and len(res.iterations) == 1
    assert_printed(res.theta_deg[1], -29.29)
    assert_printed(res.theta_deg[2], 103.8)


# --------------------------------------------------------------------------
# Damped least squares
# --------------------------------------------------------------------------

@pytest.mark.parametrize("lengths", [(1.0, 0.6), PICKPLACE_L, (1.0, 0.8, 0.6, 0.5, 0.3)],
                         ids=["2 links", "3 links", "5 links"])
def test_damped_round_trip(lengths):
    rng = np.random.default_rng(len(lengths))
    targets, _ = reachable_points(lengths, rng, 40)
    for target in targets:
        res = solve_ik(lengths, target)
        assert res.converged and res.method == "damped"
        np.testing.assert_allclose(fk(lengths, res.theta)[0], target, atol=1e-9)
        np.testing.assert_allclose(res.ee, target, atol=1e-9)
        assert len(res.theta) == len(lengths)


def test_damped_fixed_first_matches_table6():
    # Thesis table 6's problem (θ1 = 0 held) by the damped solver from the same guess.
    res = solve_ik(PICKPLACE_L, (2.5, 0.0), np.radians([0.0, -10.0, 60.0]), fixed={0: 0.0})
    assert res.free == (1, 2) and res.theta[0] == 0.0
    np.testing.assert_allclose(res.theta_deg[1:], [-29.28698, 103.81608], atol=1e-4)


def test_damped_history_starts_at_guess_and_error_falls():
    guess = np.radians([10.0, 20.0, 30.0])
    res = solve_ik(PICKPLACE_L, (1.0, 2.0), guess)
    np.testing.assert_allclose(res.iterations[0][0], [10.0, 20.0, 30.0])
    norms = [np.linalg.norm(f) for _, f in res.iterations]
    assert all(b < a for a, b in zip(norms, norms[1:]))


def _limited_arm(lo_hi):
    links = tuple(Link(length=1.0, mass=1.0, inertia=0.1, cg=0.5,
                       theta_min_deg=lo, theta_max_deg=hi) for lo, hi in lo_hi)
    return Arm(links=links)


def test_damped_joint_limits_are_clamped():
    arm = _limited_arm([(0.0, 90.0), (0.0, 180.0)])
    res = solve_ik(arm, (0.5, 1.5))
    assert res.converged
    assert 0.0 - 1e-9 <= res.theta_deg[0] <= 90.0 + 1e-9
    assert 0.0 - 1e-9 <= res.theta_deg[1] <= 180.0 + 1e-9
    for th, _ in res.iterations:
        assert 0.0 - 1e-9 <= th[0] <= 90.0 + 1e-9


def test_damped_target_only_reachable_outside_limits():
    # (0, −1.5) needs θ1 = −48.6° or −131.4°: both outside [0°, 90°].
    arm = _limited_arm([(0.0, 90.0), (0.0, 180.0)])
    with pytest.raises(IKConvergenceError, match="no start converged") as info:
        solve_ik(arm, (0.0, -1.5))
    assert not info.value.result.converged


def test_damped_unreachable_and_bad_fixed():
    with pytest.raises(UnreachableError, match=r"\(4, 0\).*0 to 3\.5 from the origin"):
        solve_ik(PICKPLACE_L, (4.0, 0.0))
    with pytest.raises(UnreachableError):
        solve_ik(PICKPLACE_L, (-1.8, 1.3), fixed={0: 0.0})
    with pytest.raises(InputError):
        solve_ik(PICKPLACE_L, (1.0, 1.0), fixed={3: 0.0})
    with pytest.raises(InputError):
        solve_ik(PICKPLACE_L, (1.0, 1.0), fixed={0: 0.0, 1: 0.0, 2: 0.0})


def test_reachable_annulus():
    centre, r_min, r_max = reachable_annulus(PICKPLACE_L, {0: 0.0})
    np.testing.assert_allclose(centre, [1.5, 0.0])
    assert (r_min, r_max) == pytest.approx((0.66, 2.0))
    centre, r_min, r_max = reachable_annulus((3.0, 1.0, 1.0), {})
    assert (r_min, r_max) == pytest.approx((1.0, 5.0))


def test_result_is_frozen(table6):
    with pytest.raises(AttributeError):
        table6.converged = False
