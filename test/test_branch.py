"""
Every form of the branch function f_b gives the same values (``kinematics.branch``).

The numpy forms (``branch_eval``, ``branch_product``), the scalar ones (``branch_scalar``,
``_abs_branch_values``, ``_branch_scalar_phi``, ``_reach_cos``) and the compiled ones
(``kernels.branch_value`` / ``branch_angles``, ``enumeration``'s ``branch_product``,
``_scan_column``, ``_abs_branch_values``, ``_branch_phi``, ``_axis_grid``) are written
apart; here they are pinned together on seeded random poses and angles of both arms.
"""

from conftest import random_q_within_limits
from ma1400_ik.kinematics import branch, enumeration, kernels, offset_wrist, RobotModel
import numpy as np
import pytest

ARMS = ('ma1400', 'wu2015')
#: f_b is a cosine (|f_b| <= 1): the forms agree to a few ulps of their terms.
F_TOL = 1e-13
BRANCH_ROWS = [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)]


def poses(name, n=40):
    model = RobotModel.builtin(name)
    Q = random_q_within_limits(model, np.random.default_rng(31), n)
    out = []
    for T in model.fk(Q):
        F = np.ascontiguousarray(model.flange_pose(T))
        P = np.empty(12)
        kernels.flange_floats(model._kernel_params, F, P)
        out.append((model, F, P))
    return out


@pytest.mark.parametrize('name', ARMS)
def test_pose_floats_are_the_pose_vectors(name):
    for model, F, P in poses(name, 5):
        g = model.geometry
        np.testing.assert_array_equal(P, branch.pose_floats(F, g))
        assert branch._as_floats(branch.pose_vectors(F, g)) == tuple(P.tolist())


@pytest.mark.parametrize('name', ARMS)
def test_branch_value_and_angles_in_every_form(name):
    rng = np.random.default_rng(5)
    for model, F, P in poses(name):
        g, prm = model.geometry, model._kernel_params
        pose = branch.pose_vectors(F, g)
        Pf = tuple(P.tolist())
        t6 = rng.uniform(-np.pi, np.pi, 16)
        for sh, el in BRANCH_ROWS:
            f_vec, th_vec, ok_vec = branch.branch_eval(g, pose, t6, sh, el)
            for k, t in enumerate(t6.tolist()):
                f_s, th_s, K = branch.branch_scalar(g, Pf, t, sh, el, angles=True)
                th_k = np.empty(6)
                f_k, K_k = kernels.branch_angles(prm, P, t, sh, el, th_k)
                assert abs(f_s - f_vec[k]) <= F_TOL
                assert abs(f_k - f_s) <= F_TOL
                assert abs(kernels.branch_value(prm, P, t, sh, el) - f_s) <= F_TOL
                assert abs(K_k - K) <= F_TOL and bool(ok_vec[k]) == (abs(K) <= 1.0 + 1e-12)
                if abs(K) <= 1.0:
                    np.testing.assert_allclose(th_k, th_s, rtol=0.0, atol=1e-12)
                    np.testing.assert_allclose(th_vec[k], th_s, rtol=0.0, atol=1e-12)
                assert abs(branch._reach_cos(g, Pf, t, sh) - K) <= F_TOL


@pytest.mark.parametrize('name', ARMS)
def test_all_four_branches_at_once(name):
    rng = np.random.default_rng(6)
    for model, F, P in poses(name):
        g, prm = model.geometry, model._kernel_params
        Pf = tuple(P.tolist())
        t6 = rng.uniform(-np.pi, np.pi, 16)
        f = np.empty((4, t6.size))
        ok = np.empty((2, t6.size), dtype=bool)
        for i, t in enumerate(t6.tolist()):
            enumeration._scan_column(prm, P, t, f, ok, i)
            abs_py = branch._abs_branch_values(g, Pf, t)
            abs_k = np.empty(6)
            enumeration._abs_branch_values(prm, P, t, abs_k)
            for k, (sh, el) in enumerate(BRANCH_ROWS):
                f_s, _, K = branch.branch_scalar(g, Pf, t, sh, el, angles=True)
                assert abs(abs_k[4 + k // 2] - enumeration._reach_cos(prm, P, t, sh)) <= 1e-15
                assert abs(f[k, i] - f_s) <= F_TOL
                assert ok[k // 2, i] == (abs(K) <= 1.0 + 1e-12)
                if abs(K) <= 1.0 + 1e-12:
                    assert abs(abs_py[k] - abs(f_s)) <= F_TOL
                    assert abs(abs_k[k] - abs_py[k]) <= F_TOL
                else:
                    assert abs_py[k] == abs_k[k] == np.inf


@pytest.mark.parametrize('name', ARMS)
def test_branch_product_in_both_forms_is_the_product_of_the_branches(name):
    rng = np.random.default_rng(7)
    for model, F, P in poses(name):
        g, prm = model.geometry, model._kernel_params
        pose = branch.pose_vectors(F, g)
        t6 = rng.uniform(-np.pi, np.pi, 16)
        G = branch.branch_product(g, pose, t6)
        scale = np.max(np.abs(G)) + 1e-300
        for k, t in enumerate(t6.tolist()):
            assert abs(enumeration.branch_product(prm, P, t) - G[k]) <= 1e-12 * scale
        # Where the four branches are all reachable, g = prod_b r |P|^2 f_b.
        terms = [branch._branch_terms(g, pose, t6, sh, el) for sh, el in BRANCH_ROWS]
        reach = np.all([np.abs(tm[3]) <= 1.0 for tm in terms], axis=0)
        prod = np.ones(t6.size)
        for (sh, el), tm in zip(BRANCH_ROWS, terms):
            f = branch.branch_eval(g, pose, t6, sh, el, angles=False)
            prod *= tm[2] * tm[5] * f
        np.testing.assert_allclose(prod[reach], G[reach], rtol=1e-9, atol=1e-12 * scale)


@pytest.mark.parametrize('name', ARMS)
def test_elbow_angle_forms(name):
    rng = np.random.default_rng(8)
    for model, F, P in poses(name, 20):
        g, prm = model.geometry, model._kernel_params
        pose = branch.pose_vectors(F, g)
        Pf = tuple(P.tolist())
        for t, phi, sh in zip(rng.uniform(-np.pi, np.pi, 8), rng.uniform(-np.pi, np.pi, 8),
                              rng.choice([-1.0, 1.0], 8)):
            f_s = branch._branch_scalar_phi(g, Pf, t, sh, phi)
            th_k = np.empty(6)
            f_k = enumeration._branch_phi(prm, P, t, sh, phi, th_k)
            f_v, th_v, _ = branch.branch_eval(g, pose, np.array([t]), sh, 1.0, phi=np.array([phi]))
            assert abs(f_k - f_s) <= F_TOL and abs(f_v[0] - f_s) <= F_TOL
            np.testing.assert_allclose(th_k, th_v[0], rtol=0.0, atol=1e-12)


@pytest.mark.parametrize('name', ARMS)
@pytest.mark.parametrize('window', [(-np.pi, np.pi), (-0.4, 1.3), (2.5, 4.0)])
def test_axis_search_forms(name, window):
    rng = np.random.default_rng(9)
    lo, hi = window
    grid = enumeration._AXIS_THETA1
    for model, F, P in poses(name, 20):
        g, prm = model.geometry, model._kernel_params
        pose = branch.pose_vectors(F, g)
        scratch = np.empty(6)
        # Two windows in one call: the first one's rows are those of a call on it alone.
        both = np.empty((2, 4, grid.size))
        enumeration._axis_grid(prm, P, np.array([lo, lo + 1.0]), np.array([hi, hi + 1.0]), both)
        alone = np.empty((1, 4, grid.size))
        enumeration._axis_grid(prm, P, np.array([lo]), np.array([hi]), alone)
        np.testing.assert_array_equal(both[0], alone[0])
        cols = both[0]
        for j in rng.integers(0, grid.size, 24):
            theta1 = grid[j]
            for row in range(4):
                f_k, t6, _ = enumeration._axis_point(
                    prm, P, theta1, enumeration._AXIS_ROOTS[row], enumeration._AXIS_ELBOWS[row],
                    lo, hi, False, scratch)
                f_py = offset_wrist._axis_values(
                    g, pose, np.array([theta1]), enumeration._AXIS_ROOTS[row],
                    enumeration._AXIS_ELBOWS[row], lo, hi)[0][0]
                if np.isfinite(t6) and min(abs(t6 - lo), abs(t6 - hi)) < 1e-9:
                    continue            # the window test may round either way at its ends
                if np.isnan(f_py):
                    assert np.isnan(f_k) and np.isnan(cols[row, j])
                else:
                    assert abs(f_k - f_py) <= F_TOL and abs(cols[row, j] - f_k) <= F_TOL
