"""The held-angle IK kernel (robopt.ik.held_pair_ik / pair_angles / pair_rates).

References: forward kinematics (the tip Σ L_i u(θ_i) must be the target) and
central finite differences of the returned angles and rates along a smooth
analytic target p(s) = c + (a cos ωs, b sin 2ωs) with smooth held angles
h(s) = h0 + β sin s (all derivatives in closed form).  FD step 1e-4: error
O(h²) ≈ 1e-8 relative to the rates; tolerance 1e-6 of the rate scale.
"""

import numpy as np
import pytest

from robopt.errors import InputError
from robopt.ik import analytic_fixed_first, analytic_fixed_last, held_pair_ik, pair_angles
from robopt.kinematics import end_effector

from conftest import random_arm


def _target(s, c, a, b, w):
    """p and its first three s-derivatives."""
    x = [c[0] + a * np.cos(w * s), -a * w * np.sin(w * s), -a * w * w * np.cos(w * s),
         a * w ** 3 * np.sin(w * s)]
    y = [c[1] + b * np.sin(2 * w * s), 2 * b * w * np.cos(2 * w * s),
         -4 * b * w * w * np.sin(2 * w * s), -8 * b * w ** 3 * np.cos(2 * w * s)]
    return [np.stack([x[k], y[k]], axis=1) for k in range(4)]


def _held(s, h0, beta):
    S = np.sin(s)[:, None]
    C = np.cos(s)[:, None]
    return [h0 + beta * S, beta * C, -beta * S, -beta * C]


@pytest.mark.parametrize("n,held_index", [(3, (2,)), (3, (0,)), (3, (1,)), (4, (1, 3)),
                                          (4, (0, 1)), (5, (0, 2, 4))])
def test_kernel_tip_and_rates_to_jerk(rng, n, held_index):
    arm = random_arm(rng, n)
    L = arm.lengths
    held_index = list(held_index)
    pair = [i for i in range(n) if i not in held_index]
    # a target curve inside the pair's reach: park the held links, then a small loop
    h0 = rng.uniform(-2, 2, len(held_index))
    beta = rng.uniform(-0.2, 0.2, len(held_index))
    r_mid = 0.5 * (abs(L[pair[0]] - L[pair[1]]) + L[pair[0]] + L[pair[1]])
    amp = 0.1 * min(L[pair[0]], L[pair[1]])
    s = np.linspace(0.0, 2.0, 41)
    hs = _held(s, h0, beta)
    base = (L[held_index] * np.stack([np.cos(h0), np.sin(h0)], 1).T).sum(1)
    centre = base + r_mid * np.array([np.cos(0.3), np.sin(0.3)])
    # the held links move by β sin s: the loop stays in reach for small β, amp
    ps = _target(s, centre, amp, amp, 1.3)
    for elbow in (1, -1):
        r = held_pair_ik(arm, ps[0], held_index, hs[0], elbow=elbow, target_rates=ps[1:],
                         held_rates=hs[1:])
        assert r.pair == tuple(pair) and np.all(r.reach > 0)
        assert np.allclose(end_effector(arm, r.theta), ps[0], atol=1e-12)
        assert np.allclose(r.theta[:, held_index], hs[0])
        rel = r.theta[:, pair[1]] - r.theta[:, pair[0]]
        assert np.all(elbow * np.sin(rel) > 0)
        # rates: central differences of the previous order
        hstep = 1e-4
        for k in range(3):
            lo = held_pair_ik(arm, _target(s - hstep, centre, amp, amp, 1.3)[0], held_index,
                              _held(s - hstep, h0, beta)[0], elbow=elbow,
                              target_rates=_target(s - hstep, centre, amp, amp, 1.3)[1:],
                              held_rates=_held(s - hstep, h0, beta)[1:])
            hi = held_pair_ik(arm, _target(s + hstep, centre, amp, amp, 1.3)[0], held_index,
                              _held(s + hstep, h0, beta)[0], elbow=elbow,
                              target_rates=_target(s + hstep, centre, amp, amp, 1.3)[1:],
                              held_rates=_held(s + hstep, h0, beta)[1:])
            f_lo = lo.theta if k == 0 else lo.rates[k - 1]
            f_hi = hi.theta if k == 0 else hi.rates[k - 1]
            fd = (f_hi - f_lo) / (2 * hstep)
            scale = max(1.0, np.abs(r.rates[k]).max())
            assert np.allclose(r.rates[k], fd, atol=1e-6 * scale), k


def test_kernel_matches_the_classic_closed_forms(arm, rng):
    pts = np.array([[1.9, 0.2], [2.1, -0.4], [1.6, 0.6]])
    for e in (1, -1):
        th_last = analytic_fixed_last(arm, pts, 0.3, e)
        got, reach = pair_angles(arm, pts, [2], [0.3], elbow=e)
        assert np.all(reach > 0)
        assert np.allclose(np.angle(np.exp(1j * (got - th_last))), 0, atol=1e-12)
        th_first = analytic_fixed_first(arm, pts, -0.2, e)
        got = pair_angles(arm, pts, [0], [-0.2], elbow=e)[0]
        assert np.allclose(np.angle(np.exp(1j * (got - th_first))), 0, atol=1e-12)


def test_kernel_flags_out_of_reach_and_bad_layouts(arm):
    r = held_pair_ik(arm, np.array([[9.0, 0.0], [1.5, 0.0]]), [2], [0.0])
    assert r.reach[0] < 0 < r.reach[1]
    with pytest.raises(InputError, match="held_index"):
        held_pair_ik(arm, np.zeros((1, 2)) + 1, [0, 1], [0.0, 0.0])
    with pytest.raises(InputError, match="pair"):
        held_pair_ik(arm, np.zeros((1, 2)) + 1, [2], [0.0], pair=(0, 2))
    with pytest.raises(InputError, match="elbow"):
        held_pair_ik(arm, np.zeros((1, 2)) + 1, [2], [0.0], elbow=0)
