"""
Tests of the compiled enumeration (``kinematics.enumeration``).

It runs ``ik_all``, cold ``ik`` and ``ik_all_many``:

- it finds the solutions ``offset_wrist.solve_all`` finds (the code it compiles, run with
  ``kernels.ENABLED = False``), row for row, on random poses and on the hard families it
  handles itself (theta5 near 0 and pi, the elbow near full stretch and fold, close pairs);
- the same on the singular families (C on and near axis 1, full stretch and fold, with
  theta5 = 0 or pi), nearly all of which it solves itself;
- it leaves only continua and rare poses to ``offset_wrist``, whose answers stand there;
- the same kernels run as plain Python (MA1400_IK_NO_JIT=1, in a child) give the same rows;
- ``ik_all_many`` is ``ik_all`` pose by pose, invalid and handed-off poses included.
"""

import os
import subprocess
import sys
import textwrap

from conftest import random_q_within_limits
from ma1400_ik.kinematics import enumeration, kernels, offset_wrist, RobotModel
from ma1400_ik.kinematics import model as model_module
from ma1400_ik.kinematics.model import DUPLICATE_TOLERANCE, MERGE_NOISE, MERGE_RADIUS
from ma1400_ik.kinematics.transforms import pose_errors
import numpy as np
import pytest
from test_kernels import build, ENUM_AGREE_TOL, PACKAGE_ROOT
from test_kinematics_singular import centre_distance, centre_on_axis, family_poses

ARMS = ('ma1400', 'wu2015')


def python_ik_all(monkeypatch, model, T, **kwargs):
    monkeypatch.setattr(kernels, 'ENABLED', False)
    try:
        return model.ik_all(T, **kwargs)
    finally:
        monkeypatch.setattr(kernels, 'ENABLED', True)


def wrapped_gap(A, B):
    """
    Return how far the rows of A and B are from being the same set, modulo 2 pi (rad).

    The largest distance from a row of one to the nearest row of the other (rows close in
    their distance from the seed may come in either order).
    """
    if A.size == 0 or B.size == 0:
        return 0.0 if A.size == B.size else np.inf
    d = np.abs((A[:, None, :] - B[None, :, :] + np.pi) % (2.0 * np.pi) - np.pi).max(axis=-1)
    return float(max(d.min(axis=0).max(), d.min(axis=1).max()))


def known_gap(model, q):
    """
    Tell whether q is in the family both paths can still miss.

    That is C within 1 cm of axis 1 and the elbow within 1e-3 rad of full stretch or fold at
    once (the strict xfail test_kinematics_singular.test_stretch_and_axis_at_once).
    """
    theta = model.q_to_theta(q)
    phi = (theta[2] + model.geometry.beta) % (2.0 * np.pi)
    elbow = min(phi, abs(phi - np.pi), 2.0 * np.pi - phi)
    return elbow < 1e-3 and centre_distance(model, theta) < 1e-2


def kernel_rows(model, T):
    """Return the compiled ``ik_all`` of T without limits, or None where it hands off."""
    T = np.ascontiguousarray(T)
    F = np.ascontiguousarray(model.flange_pose(T))
    Q = np.empty((64, 6))
    counts = np.zeros(1, dtype=np.int64)
    done, n = enumeration.ik_all_batch(model._kernel_params, F[None], T[None], 0, model.home,
                                       False, Q, np.empty(64, dtype=np.int64), 0, counts,
                                       DUPLICATE_TOLERANCE, MERGE_RADIUS, MERGE_NOISE)
    assert done == 1                                   # it fitted
    return None if counts[0] == enumeration.HANDOFF else Q[:n]


def hard_configurations(model, rng, n):
    """Return configurations of the families the compiled enumeration must handle itself."""
    Q = random_q_within_limits(model, rng, 6 * n)
    g = model.geometry
    theta = model.q_to_theta(Q)
    theta[:n, 4] = rng.choice([0.0, 1e-9, -1e-7, np.pi, np.pi - 1e-8], size=n)
    # The elbow 1e-6 .. 1e-3 rad from full stretch and from the fold (theta3 + beta = 0, pi).
    off = rng.choice([1e-6, 1e-5, 1e-4, 1e-3], size=n) * rng.choice([-1.0, 1.0], size=n)
    theta[n:2 * n, 2] = off - g.beta
    theta[2 * n:3 * n, 2] = np.pi + off - g.beta
    # Close pairs: a small theta5 together with a near-stretched elbow.
    theta[3 * n:4 * n, 4] = rng.uniform(-1e-3, 1e-3, size=n)
    theta[3 * n:4 * n, 2] = rng.uniform(-1e-3, 1e-3, size=n) - g.beta
    return model.theta_to_q(theta)


@pytest.mark.parametrize('tooled', [False, True], ids=['plain', 'tool_and_base'])
@pytest.mark.parametrize('name', ARMS)
def test_same_rows_as_the_python_enumeration(monkeypatch, name, tooled):
    model = build(name, tooled)
    rng = np.random.default_rng(17)
    Q = np.concatenate([random_q_within_limits(model, rng, 300),
                        hard_configurations(model, rng, 40)])
    Ts = model.fk(Q)
    compiled = 0
    for q, T in zip(Q, Ts):
        got = model.ik_all(T, within_limits=False)
        ref = python_ik_all(monkeypatch, model, T, within_limits=False)
        assert got.shape == ref.shape, q.tolist()
        assert wrapped_gap(got, ref) <= ENUM_AGREE_TOL, q.tolist()
        pe, oe = pose_errors(model.fk(got), T)
        assert np.all(pe <= model.tolerance) and np.all(oe <= model.tolerance)
        if kernel_rows(model, T) is None:
            continue                # offset_wrist's answer
        compiled += 1
        if known_gap(model, q):
            continue
        # The source configuration is one of the rows.
        near = np.abs((got - q + np.pi) % (2 * np.pi) - np.pi).max(axis=1).min()
        assert near < 1e-6, q.tolist()
    assert compiled >= 0.8 * len(Q)          # the compiled path did most of the work


@pytest.mark.parametrize('name', ARMS)
def test_same_rows_on_the_singular_families(monkeypatch, name):
    model = RobotModel.builtin(name)
    thetas = []
    for k, (family, offset) in enumerate([('axis', 0.0), ('axis', 1e-9), ('axis', 1e-7),
                                          ('axis', 1e-4), ('axis', 5e-3), ('stretch', 0.0),
                                          ('stretch', 1e-7), ('fold', 0.0), ('fold', 1e-5)]):
        for theta5 in (None, 0.0, np.pi):
            thetas += family_poses(family, model, offset, theta5, 6, 100 + k)
    Q = model.theta_to_q(np.array(thetas))
    handed = 0
    for q, T in zip(Q, model.fk(Q)):
        got = model.ik_all(T, within_limits=False)
        ref = python_ik_all(monkeypatch, model, T, within_limits=False)
        assert got.shape == ref.shape, q.tolist()
        assert wrapped_gap(got, ref) <= ENUM_AGREE_TOL, q.tolist()
        handed += kernel_rows(model, T) is None
    assert handed <= 0.05 * len(Q)


@pytest.mark.parametrize('name', ARMS)
def test_hands_off_only_continua_and_rare_poses(monkeypatch, name):
    model = RobotModel.builtin(name)
    rng = np.random.default_rng(4)
    Ts = model.fk(random_q_within_limits(model, rng, 500))
    assert sum(kernel_rows(model, T) is None for T in Ts) <= 5
    # A continuum (flange axis on axis 1) is handed off, and answered by the Python search.
    g = model.geometry
    T = np.eye(4)
    T[:3, 3] = [0.0, 0.0, g.d1 + g.a2 + 0.3]
    T[:3, :3] = np.diag([1.0, -1.0, -1.0])
    assert kernel_rows(model, T) is None
    np.testing.assert_array_equal(model.ik_all(T), python_ik_all(monkeypatch, model, T))


def test_plain_python_kernels_give_the_same_rows(tmp_path):
    out = tmp_path / 'rows.npz'
    child = textwrap.dedent("""
        import sys
        sys.path.insert(0, %r)
        import numpy as np
        from conftest import random_q_within_limits
        from ma1400_ik.kinematics import kernels, RobotModel
        from test_enumeration import kernel_rows
        assert not kernels.JIT
        model = RobotModel.ma1400()
        Q = random_q_within_limits(model, np.random.default_rng(8), 25)
        rows = [kernel_rows(model, T) for T in model.fk(Q)]
        np.savez(%r, *[np.full((1, 6), np.nan) if r is None else r for r in rows])
    """) % (os.path.dirname(os.path.abspath(__file__)), str(out))
    env = dict(os.environ, MA1400_IK_NO_JIT='1', PYTHONPATH=os.pathsep.join(
        [PACKAGE_ROOT, os.environ.get('PYTHONPATH', '')]))
    subprocess.run([sys.executable, '-c', child], env=env, check=True, timeout=600)
    plain = np.load(out)
    model = RobotModel.ma1400()
    Q = random_q_within_limits(model, np.random.default_rng(8), 25)
    for k, T in enumerate(model.fk(Q)):
        rows = kernel_rows(model, T)
        ref = plain['arr_%d' % k]
        if rows is None:
            assert np.isnan(ref).all()
        else:
            assert rows.shape == ref.shape and wrapped_gap(rows, ref) <= ENUM_AGREE_TOL


@pytest.mark.parametrize('within_limits', [True, False])
@pytest.mark.parametrize('name', ARMS)
def test_ik_all_many_is_ik_all_pose_by_pose(name, within_limits):
    model = build(name, True)
    rng = np.random.default_rng(23)
    Q = random_q_within_limits(model, rng, 400)
    Ts = model.fk(Q)
    Ts[3, 0, 0] += 1e-3                      # not rigid: no rows
    Ts[9, :3, 3] = [9.0, 0.0, 0.0]           # out of reach
    seed = Q[0] + 0.1
    S, counts = model.ik_all_many(Ts, seed, within_limits=within_limits)
    assert counts.shape == (400,) and counts.sum() == S.shape[0]
    assert counts[3] == 0 and counts[9] == 0
    parts = np.split(S, np.cumsum(counts)[:-1])
    for T, part in zip(Ts, parts):
        np.testing.assert_array_equal(part, model.ik_all(T, seed, within_limits))


def test_ik_all_many_grows_its_buffer_and_keeps_handed_off_poses_in_order(monkeypatch):
    monkeypatch.setattr(model_module, '_MANY_ROWS_PER_POSE', 0)     # start with 64 rows
    model = RobotModel.wu2015()
    rng = np.random.default_rng(2)
    Q = random_q_within_limits(model, rng, 60)
    Ts = model.fk(Q)
    # A pose the compiled enumeration hands off (a continuum) in the middle.
    g = model.geometry
    T = np.eye(4)
    T[:3, 3] = [0.0, 0.0, g.d1 + g.a2 + 0.3]
    T[:3, :3] = np.diag([1.0, -1.0, -1.0])
    Ts[30] = T
    S, counts = model.ik_all_many(Ts)
    assert S.shape[0] > 64                   # more rows than the first buffer held
    assert counts[30] > 0
    for T, part in zip(Ts, np.split(S, np.cumsum(counts)[:-1])):
        np.testing.assert_array_equal(part, model.ik_all(T))


def test_ik_all_many_checks_its_arguments():
    model = RobotModel.ma1400()
    with pytest.raises(ValueError, match='Ts must have shape'):
        model.ik_all_many(np.eye(4))
    S, counts = model.ik_all_many(np.zeros((0, 4, 4)))
    assert S.shape == (0, 6) and counts.shape == (0,)
    S, counts = model.ik_all_many(model.fk(np.zeros((2, 6))), seed=np.full(6, np.nan))
    assert S.shape == (0, 6) and counts.tolist() == [0, 0]


# Poses an independent hunt found the compiled enumeration missing solutions on (before the
# fixes of the reach-boundary hand-over, polishing to rounding and the axis search's
# undefined points): each is checked against the dense-search reference.
HUNT_REGRESSIONS = [
    ('ma1400', [-1.4397267325948757, -0.45895547129589165, 1.267911358419925, 2.4533125374760516,
                -2.1369897771083117, 2.591900618832603]),                  # stretch 1e-7
    ('ma1400', [1.815505770232301, -1.6703659647905482, 1.2679114584199251, -2.9463921145413323,
                -2.6956522960000155, 2.025117209535365]),                  # full stretch
    ('wu2015', [0.6983899528440101, 2.53964793335091, 1.717160353935908, -1.5820336138121522,
                1.000000082740371e-09, -2.92631940225605]),                # C 1e-7 from axis 1
    ('wu2015', [-2.177387950230881, 1.580185938104857, 1.8184776870437698, -0.8848823730308357,
                1.000000082740371e-09, -1.5921822989368755]),              # fold 1e-9, theta5 ~ 0
    ('ma1400', [-2.200992219586925, 1.746548600398691, -1.8736808951698682,
                -0.0024545336550554353, -0.6246012815911821, -3.063420596915887]),  # fold 3e-7
]


@pytest.mark.parametrize('name, q', HUNT_REGRESSIONS)
def test_hunted_poses_match_the_dense_reference(name, q):
    from reference_ik import reference_solutions
    model = RobotModel.builtin(name)
    q = np.array(q)
    T = model.fk(q)
    S = model.ik_all(T, within_limits=False)
    R = model.theta_to_q(reference_solutions(model, model.flange_pose(T), singular=True))
    assert S.shape[0] == R.shape[0]
    assert wrapped_gap(S, R) < 1e-6
    r = model.ik(T, seed=q)
    if model.within_limits(q):
        assert r.success and np.abs(r.q - q).max() < 1e-6


# Found by the same hunt: exact full stretch with theta5 exactly 0 or pi, and C 0.45 mm
# (wu2015) and 0.08 mm (ma1400) from axis 1. Both paths returned no row where the dense
# search finds two, until the axis search followed the elbow angle across the reach boundary.
HUNT_STRETCH_ON_AXIS = [
    ('wu2015', [-0.7099346625623189, -0.0903533808517123, -1.3231149675460232,
                -0.5493834991156494, 0.0, 2.260361587731846]),
    ('ma1400', [-1.9715039383187651, -0.11697776466443788, 1.2679114584199251,
                -2.3984777175839005, 3.141592653589793, -2.7579789226017217]),
]


@pytest.mark.parametrize('compiled', [True, False], ids=['compiled', 'numpy'])
@pytest.mark.parametrize('name, q', HUNT_STRETCH_ON_AXIS)
def test_exact_stretch_with_theta5_zero_or_pi(monkeypatch, name, q, compiled):
    from reference_ik import reference_solutions
    monkeypatch.setattr(kernels, 'ENABLED', compiled and kernels.ENABLED)
    model = RobotModel.builtin(name)
    q = np.array(q)
    T = model.fk(q)
    S = model.ik_all(T, within_limits=False)
    R = model.theta_to_q(reference_solutions(model, model.flange_pose(T), singular=True))
    assert S.shape[0] == R.shape[0] == 2
    assert wrapped_gap(S, R) < 1e-6
    assert np.abs((S - q + np.pi) % (2 * np.pi) - np.pi).max(axis=1).min() < 1e-6


@pytest.mark.parametrize('scale', [1.0, 1e-9])
def test_taylor_bounds_hold_on_dense_samples(scale):
    # g and g' over [t - h, t + h], sampled densely, never dip below the Taylor model's lower
    # bounds: random degree-10 spectra, some with g flat near t (a near-double root or a
    # near-flat stretch: the spectrum's low-order Taylor terms at t cancelled).
    rng = np.random.default_rng(11)
    k = np.arange(enumeration._D + 1)
    M = np.empty(enumeration._TAYLOR + 1)
    proven = 0
    for trial in range(400):
        a = rng.normal(size=k.size) * scale / (1.0 + k) ** rng.uniform(0.0, 3.0)
        b = rng.normal(size=k.size) * scale / (1.0 + k) ** rng.uniform(0.0, 3.0)
        t = rng.uniform(-np.pi, np.pi)
        h = 10.0 ** rng.uniform(-5.0, -1.5)
        if trial % 2:
            # Make g(t) and g'(t) nearly vanish: shift a[0] and a[1] sin-cos parts.
            g, g1 = enumeration._trig(a, b, t)
            a[0] -= g - rng.normal() * 1e-9 * scale * h * h
            g, g1 = enumeration._trig(a, b, t)
            a[0] -= g
        enumeration._derivative_bounds(a, b, M)
        g_low, slope_low = enumeration._taylor_bounds(a, b, M, t, h)
        x = t + np.linspace(-h, h, 2001)
        G = np.array([enumeration._trig(a, b, v) for v in x])
        assert np.abs(G[:, 0]).min() >= g_low - 1e-15 * M[0], (trial, g_low)
        assert np.abs(G[:, 1]).min() >= slope_low - 1e-15 * M[1], (trial, slope_low)
        proven += (g_low > 0.0) + (slope_low > 0.0)
    assert proven > 100           # the bounds are not vacuous


def test_close_pair_at_stretch_is_two_rows_with_the_source_among_them():
    # wu2015, the elbow 1e-7 rad from full stretch: two exact solutions 3e-6 rad apart. The
    # dense reference merges them; the enumeration once returned only the source's partner
    # (missing the source by 3e-6). Both rows solve the pose to rounding while the points
    # between them do not, so they are two solutions, and the source is one of them.
    model = RobotModel.wu2015()
    q = np.array([-1.3736777214758638, 0.8593552091563699, -1.323114867546023,
                  0.010606560752520977, 1.2675441699716359, 2.5155532103182705])
    T = model.fk(q)
    S = model.ik_all(T, within_limits=False)
    gaps = np.abs((S - q + np.pi) % (2 * np.pi) - np.pi).max(axis=1)
    assert gaps.min() < 1e-8
    partner = S[np.argsort(gaps)[1]]
    assert 1e-6 < np.sort(gaps)[1] < 1e-4
    errors = [sum(pose_errors(model.fk(x), T)) for x in (S[np.argmin(gaps)], partner)]
    assert max(errors) < 1e-14
    midpoint = S[np.argmin(gaps)] + 0.5 * ((partner - S[np.argmin(gaps)] + np.pi)
                                           % (2 * np.pi) - np.pi)
    assert sum(pose_errors(model.fk(midpoint), T)) > 100.0 * max(errors)


#: wu2015 DH angles, full stretch with C 1e-5..1e-7 m from axis 1: offset_wrist's axis search
#: once bisected a reach-boundary root onto an elbow angle where it is undefined and raised
#: a TypeError there (reached when the kernels hand a pose off, or run without numba).
TWIN_AXIS_BOUNDARY = [
    [0.5871900986367464, 1.6614183447664763, -1.3231150675460235, 0.1697590185264577,
     -1.0478272493820002, -1.1410797755437674],
    [-1.6854104886454808, 1.6614183287756892, -1.3231049675460234, 1.094739240251621,
     -0.6458384535030297, -1.9417503960740563],
    [-0.49209689497121634, -1.6614244091275532, -1.3231149685460235, -1.6188938166832438,
     0.10410791329323477, 1.8410758523967878],
]


@pytest.mark.parametrize('theta', TWIN_AXIS_BOUNDARY)
def test_the_python_enumeration_survives_an_undefined_boundary_root(monkeypatch, theta):
    model = RobotModel.wu2015()
    T = model.fk(model.theta_to_q(np.array(theta)))
    S = python_ik_all(monkeypatch, model, T, within_limits=False)
    assert S.shape[0] > 0
    pe, oe = pose_errors(model.fk(S), T)
    assert np.all(pe <= model.tolerance) and np.all(oe <= model.tolerance)


@pytest.mark.parametrize('name', ARMS)
def test_refine_brings_a_nearby_configuration_to_the_solution(name):
    model = RobotModel.builtin(name)
    rng = np.random.default_rng(17)
    params = model._kernel_params
    for q0 in random_q_within_limits(model, rng, 20):
        T = model.fk(q0)
        P = np.empty(12)
        kernels.flange_floats(params, np.ascontiguousarray(model.flange_pose(T)), P)
        q = q0 + rng.uniform(-3e-5, 3e-5, 6)
        pe, oe = pose_errors(model.fk(q), T)
        p2, o2 = kernels.refine(params, P, T, q, float(pe), float(oe), kernels.REFINE_MOVE)
        assert p2 + o2 < 1e-14
        assert (p2, o2) == pytest.approx(pose_errors(model.fk(q), T), abs=1e-15)
        assert np.abs(q - q0).max() < 1e-9
        # Never further than REFINE_MOVE from where it starts, and never worse.
        far = q0 + 1e-2
        pe, oe = pose_errors(model.fk(far), T)
        start = far.copy()
        p2, o2 = kernels.refine(params, P, T, far, float(pe), float(oe), kernels.REFINE_MOVE)
        assert np.abs(far - start).max() <= kernels.REFINE_MOVE and p2 + o2 <= pe + oe


def axis_grid(model, T):
    """Return (params, P, lo, hi, f) of the axis search's first window of T (f: (4, G))."""
    params = model._kernel_params
    P = np.empty(12)
    kernels.flange_floats(params, np.ascontiguousarray(model.flange_pose(T)), P)
    d2 = np.empty(enumeration._AXIS_T6.shape[0])
    enumeration._axis_distances(params, P, d2)
    lo, hi = np.empty(8), np.empty(8)
    assert enumeration._axis_windows(d2, enumeration._AXIS_NEAR, lo, hi) >= 1
    lo, hi = lo[:1] - offset_wrist._AXIS_MARGIN, hi[:1] + offset_wrist._AXIS_MARGIN
    f = np.empty((1, 4, enumeration._AXIS_THETA1.shape[0]))
    enumeration._axis_grid(params, P, lo, hi, f)
    return params, P, float(lo[0]), float(hi[0]), f[0]


def c_on_axis_poses(model, rng, n):
    """Flange-side poses T with C on axis 1 (the trap family of the benchmark)."""
    return [model.fk(model.theta_to_q(centre_on_axis(model, rng, 0.0))) for _ in range(n)]


@pytest.mark.parametrize('name', ARMS)
def test_window_edge_is_the_bisections_point_to_rounding(name):
    """
    _axis_window_edge's closed form lands where bisection to rounding does.

    At every grid cell where an axis-search row leaves its theta6 window while the plane
    still cuts C's circle: the point returned is inside the window, a point one stop width
    on is outside, and bisection over the cell ends within a few stop widths of it. The
    closed form itself (not its bisection fallback) must settle at most of these cells.
    """
    model = RobotModel.builtin(name)
    grid = enumeration._AXIS_THETA1
    cells = settled = 0
    for T in c_on_axis_poses(model, np.random.default_rng(41), 12):
        params, P, lo, hi, f = axis_grid(model, T)
        for row in range(4):
            root = enumeration._AXIS_ROOTS[row]
            fin = np.isfinite(f[row])
            for j in np.flatnonzero(fin[:-1] != fin[1:]):
                inside, outside = (grid[j], grid[j + 1]) if fin[j] else (grid[j + 1], grid[j])
                if (abs(enumeration._axis_ratio(params, P, outside)[0]) > 1.0
                        or np.isfinite(enumeration._axis_t6(params, P, outside, root, lo,
                                                            hi))):
                    continue
                cells += 1
                d = 1.0 if outside > inside else -1.0
                settled += any(
                    0.0 <= far <= abs(outside - inside) and np.isfinite(
                        enumeration._edge_settle(params, P, at, d, root, lo, hi))
                    for at, far in (enumeration._edge_candidate(params, P, e, inside, d)
                                    for e in (lo, hi)))
                x = enumeration._axis_window_edge(params, P, inside, outside, root, lo, hi)
                width = 4e-16 * max(1.0, abs(x))
                step = width if outside > inside else -width
                assert np.isfinite(enumeration._axis_t6(params, P, x, root, lo, hi))
                assert not np.isfinite(enumeration._axis_t6(params, P, x + step, root, lo,
                                                            hi))
                a, b = inside, outside
                while abs(b - a) > 4e-16 * max(1.0, abs(a)):
                    mid = 0.5 * (a + b)
                    if np.isfinite(enumeration._axis_t6(params, P, mid, root, lo, hi)):
                        a = mid
                    else:
                        b = mid
                assert abs(x - a) <= 8 * width
    assert cells >= 40                  # the family crosses window ends at most poses
    assert settled >= 0.9 * cells


@pytest.mark.parametrize('name', ARMS)
def test_may_gap_never_rules_out_a_gap_that_is_there(name):
    """
    _may_gap says False only where no plane of [a, b] misses C's circle.

    Checked on 400 samples of theta1 in each stretch, over C-on-axis poses (with tangency
    gaps) and random ones; both answers must occur, so the test can fail either way.
    """
    model = RobotModel.builtin(name)
    rng = np.random.default_rng(43)
    Ts = c_on_axis_poses(model, rng, 10)
    Ts += list(model.fk(random_q_within_limits(model, rng, 10)))
    said = {True: 0, False: 0}
    for T in Ts:
        params, P = model._kernel_params, np.empty(12)
        kernels.flange_floats(params, np.ascontiguousarray(model.flange_pose(T)), P)
        for _ in range(20):
            a = rng.uniform(-np.pi, np.pi)
            b = a + rng.choice([0.0044, 0.05, 1.0])
            gap = any(abs(enumeration._axis_ratio(params, P, x)[0]) > 1.0
                      for x in np.linspace(a, b, 400))
            may = enumeration._may_gap(params, P, a, b)
            assert may or not gap, (a, b)
            said[may] += 1
    assert said[True] > 20 and said[False] > 20


def grid_features(fs):
    """Return the sign changes and the dips a psi grid shows, as ``_psi_roots`` reads them."""
    changes = {i for i in range(fs.size - 1)
               if np.isfinite(fs[i]) and np.isfinite(fs[i + 1]) and fs[i] * fs[i + 1] <= 0.0}
    dips = {i for i in range(1, fs.size - 1)
            if abs(fs[i]) <= min(abs(fs[i - 1]), abs(fs[i + 1]))
            and abs(fs[i]) < enumeration._DIP_DEPTH
            and fs[i - 1] * fs[i] > 0.0 and fs[i + 1] * fs[i] > 0.0}
    return changes, dips


def smooth_grid(rng, m):
    """Return f on a psi grid of m points: smooth, with roots, dips or an undefined end."""
    x = np.linspace(-1.0, 1.0, m)
    kind = rng.integers(4)
    if kind == 0:                       # a low-degree polynomial, roots or none
        fs = np.polyval(rng.normal(size=rng.integers(2, 6)), x)
    elif kind == 1:                     # up to three turns across the grid
        k = rng.uniform(0.2, 3.0)
        fs = rng.normal() + rng.normal() * np.sin(k * np.pi * x + rng.uniform(0, 2 * np.pi))
    else:                               # a near-tangency: a dip below _DIP_DEPTH, or past zero
        fs = (10.0 ** rng.uniform(-8, 0) * (x - rng.uniform(-1, 1)) ** 2
              + rng.uniform(-2e-6, 2e-6))
    if kind == 3:                       # undefined beyond a reach edge on one side
        cut = rng.uniform(-1.0, 1.0)
        fs[x > cut if rng.integers(2) else x < cut] = np.nan
    return fs * 10.0 ** rng.uniform(-3, 1)


def test_psi_spans_leave_out_only_spans_without_roots_or_dips():
    """
    The reach boundaries' partial psi grid shows every sign change and dip of the full grid.

    ``_psi_spans`` marks the spans to evaluate from the screening samples; the points of
    the other spans (unless their mirror is marked) are interpolated. On smooth functions
    with roots, near-tangent dips and undefined ends, the partial grid must show the same
    sign changes and dips as the full one, and its interpolated points stay between their
    span's ends. Both outcomes (spans left out, spans evaluated) must occur.
    """
    m = offset_wrist._PSI_POINTS
    rng = np.random.default_rng(47)
    coarse = np.array([enumeration._psi_coarse(j, m) for j in range(m)])
    left_out = evaluated = features = 0
    for _ in range(3000):
        fs = smooth_grid(rng, m)
        part = np.where(coarse, fs, np.nan)
        fill = np.empty(m, dtype=np.bool_)
        marked = enumeration._psi_spans(part, m, fill)
        assert marked == fill.sum() and not fill[coarse].any()
        real = fill | fill[::-1] | coarse
        part[real] = fs[real]
        enumeration._psi_interpolate(part, m, fill)
        for i in np.flatnonzero(~real):
            left, right = enumeration._psi_span(i, m)
            assert coarse[left] and coarse[right] and left < i < right
            assert min(part[left], part[right]) <= part[i] <= max(part[left], part[right])
        assert grid_features(part) == grid_features(fs)
        left_out += int((~real).sum())
        evaluated += marked
        features += sum(map(len, grid_features(fs)))
    assert left_out > 0 and evaluated > 0 and features > 0
