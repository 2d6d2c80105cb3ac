"""The same numbers, computed together: a Jacobian's columns in one pass, a stroke's
translated arc-length table, the exact motions' shared timing, the fits' shared columns.

Each speed-up of session 12 is checked here against the computation it replaced, for
equality to the last bit (np.array_equal), on varied problems: the speed-ups must not
change a single search (the searches are chaotic: an ulp re-rolls what is tried next)."""

import numpy as np
import pytest
from scipy.optimize import least_squares

from robopt import synthesis as S
from robopt.errors import InputError
from robopt.fourier_fit import fit_fourier, fit_motor
from robopt.model import Arm, thesis_arm
from robopt.paths import ArcLengthTable, Ellipse, ExpressionPath, PathPiece, Polyline
from robopt.synthesis import start_on_path


def _problems():
    """Problems of every residual layout: plain, end speed (a stroke's), speed on the web."""
    arm = thesis_arm()
    table = ArcLengthTable(Ellipse((2.0, 0.5), (0.4, 0.25)))
    yield S.SynthesisProblem(arm=arm, desired=table.equal_arc(12)[0], length=table.total, terms=1)
    yield S.SynthesisProblem(arm=arm, desired=table.equal_arc(9)[0], length=table.total, terms=2,
                             end_speed_weight=0.3)
    yield S.SynthesisProblem(arm=arm.with_(web_speed=0.5), desired=table.equal_arc(15)[0],
                             length=table.total, terms=3, web=True, speed=1.5)
    two = Arm(links=arm.links[:2], units="ft-slug-s", theta0=(0.0, 0.0), omega0=(0.0, 0.0))
    yield S.SynthesisProblem(arm=two, desired=table.equal_arc(10)[0], length=table.total, terms=1,
                             end_speed_weight=0.3)


def _designs(problem, rng, count=6):
    base = np.tile(np.r_[[8.0], np.tile([2.0, 3.0, 1.0], problem.terms)], problem.arm.n)
    for _ in range(count):
        yield base * rng.uniform(0.3, 1.7, base.size) * rng.choice([-1.0, 1.0], base.size)
    yield base * 100.0  # a motion that leaves the path (samples never reached)


def test_the_residuals_of_many_designs_are_each_ones_own_to_the_bit():
    rng = np.random.default_rng(12)
    compared = 0
    for prob in _problems():
        for x0 in _designs(prob, rng):
            # a finite-difference Jacobian's columns: x0 moved by 1e-7 in each coordinate
            X = [x0 + np.eye(x0.size)[i] * 1e-7 * max(1.0, abs(x0[i])) for i in range(x0.size)]
            many = prob.residuals_many(X)
            assert len(many) == len(X)
            for x, r in zip(X, many):
                one = prob.residuals(x)
                assert r.shape == one.shape and np.array_equal(r, one)
                compared += 1
    assert compared > 200


def test_a_search_with_the_columns_together_is_the_search_one_by_one():
    # the whole Levenberg-Marquardt run: the same iterates, the same end (serial: SciPy's
    # own map over the tracker's one-by-one residuals)
    prob = next(iter(_problems()))
    x0 = S.thesis_guess(3, 1) * 1.1
    runs = []
    for batched in (True, False):
        tracker = S._Tracker(prob)
        kw = {"workers": S._ColumnBatch(tracker)} if batched else {}
        res = least_squares(lambda x, tr=tracker: tr.residuals(x, ""), x0, method="lm",
                            diff_step=1e-7, gtol=1e-12, max_nfev=300, **kw)
        runs.append((res.x, res.cost, tracker.nfev, tracker.best))
    (xa, ca, na, ba), (xb, cb, nb, bb) = runs
    assert np.array_equal(xa, xb) and ca == cb and na == nb and ba == bb
    assert na > 50  # (a search of some length, not one step)


def test_a_translated_table_is_the_table_of_the_translate():
    path = ExpressionPath("2.0 + (0.28 + 0.035*tanh(3*sin(6*u)))*cos(u)",
                          "-0.3 + (0.28 + 0.035*tanh(3*sin(6*u)))*sin(u)", u_range=(0.0, 2 * np.pi))
    poly = Polyline([(1.8, -0.2), (2.2, -0.2), (2.2, 0.3), (1.9, 0.1)])
    for parent in (path, poly):
        for u0, u1 in ((0.0, 0.3), (0.21, 0.66)):
            piece = PathPiece(parent, u0, u1, offset=(0.0, 0.1))
            moved = PathPiece(parent, u0, u1, offset=(0.003, 0.0998))
            a, b = ArcLengthTable(piece).translated(moved), ArcLengthTable(moved)
            s = np.linspace(0.0, b.total, 97)
            assert a.total == b.total and a.path is moved
            assert np.array_equal(a.u_of_s(s), b.u_of_s(s))
            assert all(np.array_equal(p, q) for p, q in zip(a.frame_at_s(s), b.frame_at_s(s)))
            assert np.array_equal(a.equal_arc(20)[0], b.equal_arc(20)[0])
            assert np.array_equal(a.breakpoints_s, b.breakpoints_s)
            assert np.array_equal(a.stationary_s, b.stationary_s)
    # not a translate: refused, naming the path
    with pytest.raises(InputError, match="translate"):
        ArcLengthTable(PathPiece(path, 0.0, 0.3)).translated(PathPiece(path, 0.0, 0.31))


def test_the_held_angles_scored_together_are_each_scored_alone():
    # resolved_motions scores every held end angle of a resolution on one shared timing law
    # and frame, all the ends' samples in one inverse-kinematics and dynamics pass
    # (scored_ends); one end at a time, each timed again (resolved_torques), the torques and
    # the least |sin| are the same to the bit — on three and four links, turning with the
    # bearing or not, and with ends that no branch starts from (None both ways)
    from robopt.model import Link
    from robopt.synthesis_starts import (SCORE_SAMPLES, held_sets, path_corners, resolved_torques,
                                         scored_ends, shared_timing)
    four = Arm(links=(Link(length=1.0, mass=0.3, inertia=0.1, cg=0.5),
                      Link(length=0.9, mass=0.25, inertia=0.08, cg=0.45),
                      Link(length=0.8, mass=0.2, inertia=0.06, cg=0.4),
                      Link(length=0.6, mass=0.1, inertia=0.03, cg=0.3)), units="ft-slug-s")
    cases = [(thesis_arm(), Ellipse((2.0, 0.3), (0.35, 0.2)), "natural"),
             (thesis_arm(), Polyline([(1.8, -0.2), (2.2, -0.2), (2.2, 0.3), (1.9, 0.1)]), "stops"),
             (four, ExpressionPath("0.9*cos(u)", "0.9*sin(u) + 0.2", u_range=(0.0, 2 * np.pi)), "stops")]
    compared = 0
    for arm0, path, kind in cases:
        table = ArcLengthTable(path)
        arm, _ = start_on_path(arm0, path.point(np.array([0.0]))[0])
        corners = path_corners(table)
        scoring = shared_timing(kind, path, table, corners, 1.0, SCORE_SAMPLES)
        for hidx in held_sets(arm.n).values():
            h0 = np.asarray(arm.theta0)[list(hidx)]
            ends = [h0 + a for a in np.linspace(0.0, 2 * np.pi, 24, endpoint=False)]
            for follow in (False, True):
                together = scored_ends(arm, table, scoring, hidx, ends, follow)
                for h, got in zip(ends, together):
                    try:
                        _, T, worst = resolved_torques(arm, path, table, corners, 1.0, hidx, h, kind,
                                                       samples=SCORE_SAMPLES, follow=follow)
                    except ValueError:
                        assert got is None
                        continue
                    assert got is not None and np.array_equal(got[0], T) and got[1] == worst
                    compared += 1
    assert compared > 300


def test_the_pairs_motions_in_blocks_are_each_unwrapped_on_its_own():
    # pair_angles with blocks=B: B motions one after another, the same angles as B calls
    from robopt.ik import pair_angles
    rng = np.random.default_rng(3)
    L = np.array([1.5, 1.17, 0.833])
    for _ in range(20):
        B, N = int(rng.integers(2, 6)), int(rng.integers(3, 40))
        # targets that wind round the base (the unwrap matters)
        a = np.cumsum(rng.uniform(0.0, 0.9, (B, N)), axis=1)
        target = np.stack([2.2 * np.cos(a), 2.2 * np.sin(a)], axis=-1)
        held = rng.uniform(-np.pi, np.pi, (B, N, 1))
        one = [pair_angles(L, target[b], (2,), held[b]) for b in range(B)]
        th, reach = pair_angles(L, target.reshape(-1, 2), (2,), held.reshape(-1, 1), blocks=B)
        assert np.array_equal(th, np.concatenate([o[0] for o in one]))
        assert np.array_equal(reach, np.concatenate([o[1] for o in one]))
    with pytest.raises(InputError, match="blocks"):
        pair_angles(L, np.ones((5, 2)), (2,), np.zeros((5, 1)), blocks=2)


def test_a_motions_fit_shares_its_columns_and_its_refinement_its_model_terms():
    # the frequency grid's cos/sin columns computed once per motion, and the refinement's
    # model and Jacobian sharing cos(b t), sin(b t) at the same design: the same numbers
    # (the grid frequency chosen, the model, the Jacobian). (Whole fits are not compared to
    # the bit: a degenerate third term, or a refinement stopped at its evaluation cap, turns
    # the ulps that NumPy's SIMD loops give with another memory alignment into different
    # designs — run to run, in the code before as well)
    from robopt.fourier_fit import (_jacobian, _model, _Terms, best_frequency, frequency_grid,
                                    grid_columns)
    t = np.linspace(0.0, 0.8, 201)
    T = np.column_stack([3 * np.sin(7 * t) + 0.5 * np.cos(19 * t), np.exp(-t) * 4 - 1,
                         np.where(t < 0.4, 2.0, -2.0) * np.sin(11 * t)])
    grid = frequency_grid(t)
    cols = grid_columns(t, grid)
    assert np.array_equal(cols[0], np.cos(np.outer(t, grid)))
    assert np.array_equal(cols[1], np.sin(np.outer(t, grid)))
    for j in range(3):
        b = []
        for _ in range(3):
            g = best_frequency(t, T[:, j], b, grid, cols)
            assert g == best_frequency(t, T[:, j], b, grid)
            b.append(g)
    rng = np.random.default_rng(5)
    for K in (1, 2, 3):
        terms = _Terms(t, K)
        for _ in range(5):
            p = rng.normal(size=1 + 3 * K) * 3
            m, J = _model(p, t, K, terms), _jacobian(p, t, K, terms)   # (J from the cache)
            assert np.array_equal(m, _model(p.copy(), t, K)) and np.array_equal(J, _jacobian(p.copy(), t, K))
    # and a whole well-posed fit (one term) agrees with each motor's own to rounding
    x = fit_fourier(t, T, 1)
    assert np.allclose(x, np.concatenate([fit_motor(t, T[:, j], 1) for j in range(3)]), rtol=1e-9, atol=1e-12)
