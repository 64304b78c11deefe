"""
The singular families: C on axis 1, the elbow at full stretch or fold, theta5 in {0, pi}.

Each family is generated in DH angles straight from the DH table (no solver code), at the
offsets 0, 1e-12, 1e-9, 1e-7 and 1e-5 from its singularity, on the paper's geometry and on
the real MA1400's. The judge is the dense-search reference of ``reference_ik`` with its
theta1 and elbow-angle searches: ``ik_all`` must return its solution set, one row per
solution, every row FK-verified, and ``ik`` the solution nearest the seed.
"""

import math

from conftest import FK_TOL, wrap
from ma1400_ik.kinematics import enumeration, kernels, RobotModel
from ma1400_ik.kinematics.config import DEFAULTS
import ma1400_ik.kinematics.stretch_on_axis as axis_search
from ma1400_ik.kinematics.transforms import pose_errors
import numpy as np
import pytest
from reference_ik import dh_matrix, reference_solutions, same_solution

OFFSETS = (0.0, 1e-12, 1e-9, 1e-7, 1e-5)
#: How closely a returned row must match a reference row or the source (rad). At a double
#: root a pose exact to rounding pins the joints only to about sqrt(1e-16).
SINGULAR_Q_TOL = 1e-6
#: Two rows closer than this (rad, every joint) are called near-duplicates here.
NEAR_DUPLICATE = 1e-6
#: Joint limits wide enough that every solution is legal (two windings of each joint).
WIDE = 2.0 * math.pi


def paper_model(**overrides):
    """Build the paper's geometry (Wu et al. 2015, Table I) with wide limits."""
    builder = RobotModel.wu2015
    return _widened(builder(), overrides)


def real_model(**overrides):
    """Build the real MA1400 geometry and joint signs with wide limits."""
    params = dict(DEFAULTS)
    params['dh.a'] = [0.150, 0.614, 0.200, 0.0, 0.030, 0.0]
    params['dh.d'] = [0.450, 0.0, 0.0, 0.640, 0.0, 0.200]
    params['joint_sign'] = [1.0, 1.0, -1.0, -1.0, -1.0, -1.0]
    return _widened(RobotModel.from_parameters(params), overrides)


def _widened(model, overrides):
    params = dict(DEFAULTS)
    params['dh.a'] = model.dh.a.tolist()
    params['dh.d'] = model.dh.d.tolist()
    params['dh.alpha'] = model.dh.alpha.tolist()
    params['dh.theta_offset'] = model.dh.theta_offset.tolist()
    params['joint_sign'] = model.joint_sign.tolist()
    params['joint_offset'] = model.joint_offset.tolist()
    params['joint_limits.lower'] = [-WIDE] * 6
    params['joint_limits.upper'] = [WIDE] * 6
    params.update(overrides)
    return RobotModel.from_parameters(params)


GEOMETRIES = {'paper': paper_model, 'real': real_model}
_MODELS = {}


def geometry(name):
    if name not in _MODELS:
        _MODELS[name] = GEOMETRIES[name]()
    return _MODELS[name]


# ---------------------------------------------------------------------------- generators
# DH angles theta (rad) built from the DH table only; beta = atan2(d4, a3) is the angle of
# the forearm, so the elbow angle is phi = theta3 + beta (0: full stretch, pi: fold).

def _forearm(model):
    a, d = model.dh.a, model.dh.d
    return math.hypot(a[2], d[3]), math.atan2(d[3], a[2])


def centre_on_axis(model, rng, offset, theta5=None):
    """
    DH angles whose frame-4 origin C is ``offset`` (m) from axis 1, signed along x1.

    The radial coordinate of C in the arm plane is a1 + a2 cos t2 + L cos(t2 + t3 + beta).
    """
    a = model.dh.a
    L, beta = _forearm(model)
    while True:
        t = rng.uniform(-math.pi, math.pi, 6)
        k = (offset - a[0] - a[1] * math.cos(t[1])) / L
        if abs(k) < 0.98:
            break
    t[2] = rng.choice([-1.0, 1.0]) * math.acos(k) - beta - t[1]
    if theta5 is not None:
        t[4] = theta5
    return t


def elbow_at(model, rng, phi, theta5=None):
    """DH angles with elbow angle ``phi`` (rad): near 0 full stretch, near pi fold."""
    _, beta = _forearm(model)
    t = rng.uniform(-math.pi, math.pi, 6)
    t[2] = phi - beta
    if theta5 is not None:
        t[4] = theta5
    return t


def centre_distance(model, theta):
    """|C_xy| (m) of DH angles, by multiplying the first four DH matrices."""
    a, d, alpha = model.dh.a, model.dh.d, model.dh.alpha
    T = np.eye(4)
    for i in range(4):
        T = T @ dh_matrix(np.array([theta[i]]), d[i], a[i], alpha[i])[0]
    return math.hypot(T[0, 3], T[1, 3])


def turn_z(angle):
    """Return Rz(angle) (4, 4), a turn about axis 1 (rad)."""
    c, s = math.cos(angle), math.sin(angle)
    R = np.eye(4)
    R[:2, :2] = [[c, -s], [s, c]]
    return R


def turned(model, T, angle, spin):
    """Return T turned by ``angle`` (rad) about axis 1, or with ``spin`` its flange about z6."""
    if not spin:
        return turn_z(angle) @ T
    F = model._T_dh_base @ T @ model._T_tool_flange
    return model.T_base_dh @ F @ turn_z(angle) @ np.linalg.inv(model._T_tool_flange)


def jacobian(model, theta):
    """Geometric Jacobian (6, 6) of the flange (linear; angular) and the flange pose (4, 4)."""
    a, d, alpha = model.dh.a, model.dh.d, model.dh.alpha
    T = np.eye(4)
    origins, axes = [T[:3, 3].copy()], [T[:3, 2].copy()]
    for i in range(6):
        T = T @ dh_matrix(np.array([theta[i]]), d[i], a[i], alpha[i])[0]
        origins.append(T[:3, 3].copy())
        axes.append(T[:3, 2].copy())
    p = origins[-1]
    J = np.array([np.r_[np.cross(axes[i], p - origins[i]), axes[i]] for i in range(6)]).T
    return J, T


def fold_pose(model, rng, offset):
    """
    Make a flange pose ``offset`` off a fold point (det J = 0 away from stretch and axis 1).

    theta5 is moved until det J changes sign, and bisected to the fold; the pose is then
    moved by ``offset`` along the normal of the fold (the left null vector of J, as a twist
    at the flange origin). On one side of the fold two solutions are near, on the other none.

    :return: (T_flange (4, 4), DH angles of the fold point (6,)).
    """
    L, beta = _forearm(model)
    while True:
        theta = rng.uniform(-math.pi, math.pi, 6)
        if abs(math.sin(theta[2] + beta)) < 0.2 or centre_distance(model, theta) < 0.1:
            continue
        grid = np.linspace(-math.pi, math.pi, 721)

        def det(t5):
            th = theta.copy()
            th[4] = t5
            return np.linalg.det(jacobian(model, th)[0])

        values = np.array([det(t5) for t5 in grid])
        changes = np.flatnonzero(values[:-1] * values[1:] < 0.0)
        if changes.size:
            break
    i = rng.choice(changes)
    lo, hi, flo = grid[i], grid[i + 1], values[i]
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        fm = det(mid)
        if fm * flo > 0.0:
            lo, flo = mid, fm
        else:
            hi = mid
    theta[4] = 0.5 * (lo + hi)
    J, T = jacobian(model, theta)
    n = np.linalg.svd(J)[0][:, -1]                    # normal of the range of J
    v, omega = offset * n[:3], offset * n[3:]
    angle = np.linalg.norm(omega)
    R = np.eye(3)
    if angle > 0.0:
        k = omega / angle
        K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
        R = np.eye(3) + math.sin(angle) * K + (1.0 - math.cos(angle)) * K @ K
    out = np.eye(4)
    out[:3, :3] = R @ T[:3, :3]
    out[:3, 3] = T[:3, 3] + v
    return out, theta


# ---------------------------------------------------------------------------- the judge

def near(S, q):
    """Max-joint distance (rad, wrapped) from q to the nearest row of S (inf when empty)."""
    if len(S) == 0:
        return math.inf
    return float(np.min(np.max(np.abs(wrap(S - q)), axis=1)))


def matched(model, T, S, q):
    """
    Return the distance (rad) from q to the nearest row of S, or 0.0 for the same solution.

    0.0 when a row further than SINGULAR_Q_TOL is still the same solution by the
    reference's rule.

    Full stretch with C on axis 1 at once pins the joints only to about 1e-5 rad along a
    curve of solutions to rounding: two rows on it are one solution (``same_solution``).
    """
    d = near(S, q)
    if d <= SINGULAR_Q_TOL or not math.isfinite(d):
        return d
    for s in S:
        if (np.max(np.abs(wrap(s - q))) <= 1e-4
                and same_solution(model, T, model.q_to_theta(s), model.q_to_theta(q))):
            return 0.0
    return d


def closest_pair(S):
    gaps = [np.max(np.abs(wrap(S[i] - S[j]))) for i in range(len(S)) for j in range(i)]
    return min(gaps) if gaps else math.inf


def judge(model, theta, seed_offset=1e-4, rng=None, T=None):
    """
    Check ik_all and ik on the pose of DH angles ``theta``; return a list of defects.

    Defects: source missed, a reference row missed, rows the reference does not have,
    near-duplicates, unverified rows, ik not returning the nearest solution or failing.
    With ``T`` given, ``theta`` only seeds ``ik`` (it need not solve T).
    """
    q = model.theta_to_q(theta)
    source = T is None
    T = model.fk(q) if source else T
    S = model.ik_all(T, within_limits=False)
    ref = model.theta_to_q(reference_solutions(model, T, singular=True))
    bad = []
    if source and matched(model, T, S, q) > SINGULAR_Q_TOL:
        bad.append('source missed (%.2g)' % near(S, q))
    missed = [r for r in ref if matched(model, T, S, r) > SINGULAR_Q_TOL]
    if missed:
        bad.append('%d of %d reference rows missed' % (len(missed), len(ref)))
    extra = [s for s in S if matched(model, T, ref, s) > SINGULAR_Q_TOL]
    if extra:
        bad.append('%d rows not in the reference' % len(extra))
    if len(S) != len(ref):
        bad.append('%d rows, reference %d' % (len(S), len(ref)))
    if closest_pair(S) <= NEAR_DUPLICATE:
        bad.append('near-duplicate rows (%.2g)' % closest_pair(S))
    if len(S):
        pe, oe = pose_errors(model.fk(S), T)
        if not (np.all(pe <= FK_TOL) and np.all(oe <= FK_TOL)):
            bad.append('unverified row')
    rng = rng or np.random.default_rng(0)
    for seed in (q, q + rng.uniform(-seed_offset, seed_offset, 6)):
        r = model.ik(T, seed=seed)
        if not r.success:
            if len(ref) or r.status != 'unreachable':
                bad.append('ik %s' % r.status)
            continue
        pe, oe = pose_errors(model.fk(r.q), T)
        if not (pe <= FK_TOL and oe <= FK_TOL):
            bad.append('ik unverified')
        # The nearest solution: every reference row at its winding nearest the seed.
        wound = ref + 2.0 * math.pi * np.round((seed - ref) / (2.0 * math.pi))
        best = np.min(np.max(np.abs(wound - seed), axis=1)) if len(ref) else math.inf
        got = float(np.max(np.abs(r.q - seed)))
        if got > best + SINGULAR_Q_TOL and len(ref):
            nearest = wound[np.argmin(np.max(np.abs(wound - seed), axis=1))]
            if matched(model, T, nearest[None], r.q) == 0.0:
                continue                   # the same solution as the nearest, to rounding
        if got > best + SINGULAR_Q_TOL:
            bad.append('ik moved %.3g, nearest %.3g' % (got, best))
    return bad


def family_poses(name, model, offset, theta5, count, seed):
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(count):
        if name == 'axis':
            out.append(centre_on_axis(model, rng, offset * rng.choice([-1.0, 1.0]), theta5))
        elif name == 'stretch':
            out.append(elbow_at(model, rng, offset * rng.choice([-1.0, 1.0]), theta5))
        else:
            out.append(elbow_at(model, rng, math.pi + offset * rng.choice([-1.0, 1.0]),
                                theta5))
    return out


# ---------------------------------------------------------------------------- tests

def test_generators_put_the_pose_where_they_say():
    for name in GEOMETRIES:
        model = geometry(name)
        rng = np.random.default_rng(5)
        for offset in OFFSETS:
            theta = centre_on_axis(model, rng, offset)
            assert centre_distance(model, theta) == pytest.approx(offset, abs=1e-14)
            theta = elbow_at(model, rng, offset)
            assert theta[2] + _forearm(model)[1] == pytest.approx(offset, abs=1e-15)


@pytest.mark.parametrize('family', ['axis', 'stretch', 'fold'])
@pytest.mark.parametrize('offset', OFFSETS)
@pytest.mark.parametrize('name', sorted(GEOMETRIES))
def test_family_matches_the_reference(name, family, offset):
    model = geometry(name)
    seed = 1000 * OFFSETS.index(offset) + 17 * len(family) + len(name)
    rng = np.random.default_rng(seed)
    for theta in family_poses(family, model, offset, None, 3, seed):
        assert judge(model, theta, rng=rng) == [], theta.tolist()


@pytest.mark.parametrize('theta5', [0.0, 1e-9, -1e-9, math.pi])
@pytest.mark.parametrize('family', ['axis', 'stretch'])
@pytest.mark.parametrize('offset', [0.0, 1e-9, 1e-5])
@pytest.mark.parametrize('name', sorted(GEOMETRIES))
def test_theta5_zero_or_pi_with_a_singular_arm(name, family, offset, theta5):
    model = geometry(name)
    seed = 7 + 1000 * [0.0, 1e-9, 1e-5].index(offset) + int(1e9 * theta5) + len(family)
    rng = np.random.default_rng(seed)
    for theta in family_poses(family, model, offset, theta5, 2, seed):
        assert judge(model, theta, rng=rng) == [], theta.tolist()


# The issue's reproductions (joint values on the paper's geometry, its default limits).
THETA5_PI_ON_AXIS = [-2.9048263151512286, -0.06427974161672667, -1.3718264607618174,
                     2.2104192633333324, 3.141592653589793, 0.1579849734831229]
WRONG_JOINT_LIMITS_ON_AXIS = [2.608157255074704, 0.9831053381107595, 1.894576840376752,
                              0.009476625842266717, 2.933345717634444, 2.9596045412672933]
ON_AXIS_MOVED_2_9 = [1.809923784172467, 1.8840042740110348, 1.2717395561479794,
                     -1.1215413512069445, -0.5736127903910115, -0.8142388162314917]
STRETCH_1E_5_THREE_OF_FOUR = [1.0762804890789495, 0.2274021440217564, -1.3231049675460234,
                              -1.9583342902396255, -0.09411321306372056, -1.105593468292804]
FOLD_POINT_41_ROWS = np.array([
    [-0.43356418607269936, -0.8086700707606795, -0.39758623367897855, 1.0221486139224925],
    [-0.9010768182387368, 0.3935135951785091, 0.18222957510360108, -0.3530843538754187],
    [0.009091984814779982, 0.43726395582714356, -0.8992872559680392, 1.258153379224253],
    [0.0, 0.0, 0.0, 1.0]])


@pytest.mark.parametrize('q, count', [(THETA5_PI_ON_AXIS, 4), (WRONG_JOINT_LIMITS_ON_AXIS, 8),
                                      (ON_AXIS_MOVED_2_9, 8), (STRETCH_1E_5_THREE_OF_FOUR, 4)])
def test_issue_reproductions(q, count):
    model = RobotModel.wu2015()
    q = np.array(q)
    T = model.fk(q)
    S = model.ik_all(T, within_limits=False)
    assert len(S) == count
    assert near(S, q) <= 1e-9
    r = model.ik(T, seed=q)
    assert r.success and r.status == 'success', r.status
    assert np.max(np.abs(r.q - q)) <= 1e-9
    assert judge(paper_model(), model.q_to_theta(q)) == []


def test_fold_point_pose_gives_one_row_per_solution():
    model = RobotModel.wu2015()
    S = model.ik_all(FOLD_POINT_41_ROWS, within_limits=False)
    ref = model.theta_to_q(reference_solutions(model, FOLD_POINT_41_ROWS, n=400000,
                                               singular=True))
    assert len(ref) == 10
    assert len(S) == 10
    for r in ref:
        assert near(S, r) <= SINGULAR_Q_TOL


@pytest.mark.parametrize('offset', OFFSETS + tuple(-x for x in OFFSETS[1:]))
@pytest.mark.parametrize('name', sorted(GEOMETRIES))
def test_fold_points_two_solutions_one_or_none(name, offset):
    # On one side of a fold two solutions approach each other (about sqrt(offset) apart),
    # at the fold they are one double root (one row), on the other side there is none.
    model = geometry(name)
    rng = np.random.default_rng(31 + len(name))
    for _ in range(2):
        T, theta = fold_pose(model, rng, offset)
        assert judge(model, theta, T=T) == [], (theta.tolist(), offset)


#: DH angles (MA1400) with the elbow 1e-5 rad short of the fold, and a turn (rad) of the
#: flange about axis 6 (found by a hunt comparing ik_all of a pose with that of the pose
#: with its flange turned, which turns theta6 alone). Near the fold the pose's own root of g
#: (theta6 = 6.16642) sits in a wide bracket, and four safeguarded Newton steps left the
#: kernels' candidate 1.5e-3 rad short of it. The root will not polish there (a corner at
#: the reach boundary), and the scan around the candidate (1e-3 rad each way) missed it:
#: ik_all and ik seeded at the source returned another solution 0.2 rad away.
FOLD_ROOT_OF_G_SHORT = ([1.5450460886376671, -1.2990250879463185, 1.873671195169868,
                         -1.3413338129972192, 1.4388958689602314, -1.6976205685008925],
                        1.580858893929853)


def test_a_root_of_g_near_the_fold_is_closed_before_its_scan(monkeypatch):
    model = geometry('real')
    theta, turn = FOLD_ROOT_OF_G_SHORT
    theta = np.array(theta)
    assert math.pi - abs(elbow_angle(model, theta)) == pytest.approx(1e-5, rel=1e-6)
    T = turned(model, model.fk(model.theta_to_q(theta)), turn, spin=True)
    theta[5] = wrap(theta[5] + turn)
    q = model.theta_to_q(theta)
    for compiled in (True, False):
        monkeypatch.setattr(kernels, 'ENABLED', compiled)
        assert near(model.ik_all(T, within_limits=False), q) <= SINGULAR_Q_TOL, compiled
    monkeypatch.setattr(kernels, 'ENABLED', True)
    assert judge(model, theta, T=T) == []


def continuum_pose(model, wz, gamma=0.7, height=0.8):
    """Make a flange pose on axis 1 with its axis along +-z: theta1, theta6 turn together."""
    d = model.dh.d
    T = np.eye(4)
    T[:3, 0] = [math.cos(gamma), math.sin(gamma), 0.0]
    T[:3, 2] = [0.0, 0.0, wz]
    T[:3, 1] = np.cross(T[:3, 2], T[:3, 0])
    T[2, 3] = d[0] + wz * (height - d[5])
    return T


@pytest.mark.parametrize('wz', [1.0, -1.0])
@pytest.mark.parametrize('name', sorted(GEOMETRIES))
def test_continuum_members_are_evenly_spaced_and_ik_takes_the_nearest_point(name, wz):
    from ma1400_ik.kinematics.offset_wrist import CONTINUUM_SAMPLES
    model = geometry(name)
    T = continuum_pose(model, wz)
    S = model.ik_all(T, within_limits=False)
    pe, oe = pose_errors(model.fk(S), T)
    assert np.all(pe <= FK_TOL) and np.all(oe <= FK_TOL)
    theta = model.q_to_theta(S)
    spacing = 2.0 * math.pi / CONTINUUM_SAMPLES
    groups = {}
    for row in theta:
        key = tuple(np.round(row[1:5], 6))          # theta2..5 are constant on a branch
        groups.setdefault(key, []).append(row)
    assert len(groups) >= 2
    for rows in groups.values():
        rows = np.array(rows)
        assert len(rows) == CONTINUUM_SAMPLES
        t6 = np.sort(np.mod(rows[:, 5], 2.0 * math.pi))
        gaps = np.diff(np.r_[t6, t6[0] + 2.0 * math.pi])
        np.testing.assert_allclose(gaps, spacing, atol=1e-9)
    # A seed between two members: ik returns the exact point of the circle, not a sample.
    rng = np.random.default_rng(3)
    for q in S[::17]:
        for alpha in (0.4 * spacing, -0.3 * spacing):
            moved = None
            for turn in (1.0, -1.0):
                cand = q.copy()
                cand[0] += alpha
                cand[5] += turn * alpha
                if np.max(pose_errors(model.fk(cand), T)) <= FK_TOL:
                    moved = cand
            assert moved is not None
            seed = moved + rng.uniform(-1e-6, 1e-6, 6)
            r = model.ik(T, seed=seed)
            assert r.success
            assert max(pose_errors(model.fk(r.q), T)) <= FK_TOL
            assert np.max(np.abs(r.q - seed)) <= 2e-6
            assert near(S, seed) > 0.2 * spacing


def test_ik_path_does_not_retry_a_block_at_every_unreachable_pose(monkeypatch):
    from ma1400_ik.kinematics import kernels, warm
    model = geometry('real')
    q0 = np.array([0.3, 0.2, -0.1, 0.4, 0.6, 0.2])
    T0 = model.fk(q0)
    Ts = np.repeat(T0[None], 160, axis=0)
    Ts[:, 0, 3] += np.r_[np.linspace(0.0, 0.01, 20), np.full(120, 5.0), np.linspace(0.01, 0.0, 20)]
    calls = []
    original = warm.path_block

    def counting(*args):
        calls.append(1)
        return original(*args)

    # The block path is the numpy warm path's (the compiled chain has no blocks).
    monkeypatch.setattr(kernels, 'ENABLED', False)
    monkeypatch.setattr(warm, 'path_block', counting)
    Q, ok = model.ik_path(Ts, q0)
    monkeypatch.setattr(kernels, 'ENABLED', True)
    assert calls                              # the blocks ran
    assert not ok[20:140].any() and ok[:20].all() and ok[140:].all()
    assert len(calls) <= 10, len(calls)
    prev = q0
    for i, T in enumerate(Ts):
        r = model.ik(T, prev)
        assert r.success == ok[i]
        if r.success:
            np.testing.assert_allclose(Q[i], r.q, atol=1e-12)
            prev = r.q


def stretch_on_axis(model, rng, offset, phi):
    """DH angles with elbow angle ``phi`` and C ``offset`` (m) from axis 1 at once."""
    a = model.dh.a
    L, beta = _forearm(model)
    t = rng.uniform(-math.pi, math.pi, 6)
    # a1 + a2 cos t2 + L cos(t2 + phi) = offset, as A cos t2 + B sin t2 = offset - a1.
    A, B = a[1] + L * math.cos(phi), -L * math.sin(phi)
    t[1] = math.atan2(B, A) + rng.choice([-1.0, 1.0]) * math.acos((offset - a[0])
                                                                  / math.hypot(A, B))
    t[2] = phi - beta
    return t


@pytest.mark.parametrize('name', sorted(GEOMETRIES))
def test_stretch_with_c_1mm_from_axis(name):
    """
    Full stretch (elbow angle 0..1e-5) with C 1e-3 m from axis 1: nearly always exact.

    The axis search follows the elbow angle across the reach boundary. Before it did, all
    16 of these poses had defects on both geometries. Now none on either: the one the real
    arm had (a row 4.9e-6 rad from the reference's) went when the reference took its rows
    to the exact roots (``reference_ik.polish``): it was the reference's row that was off.
    """
    model = geometry(name)
    rng = np.random.default_rng(21)
    bad = 0
    for i in range(16):
        phi = (0.0, 1e-9, 1e-7, 1e-5)[i % 4]
        theta = stretch_on_axis(model, rng, 1e-3 * rng.choice([-1.0, 1.0]),
                                phi * rng.choice([-1.0, 1.0]))
        bad += bool(judge(model, theta))
    assert bad == 0


#: Full stretch with C 1e-5 m from axis 1 (DH angles): the reduction places the source, and a
#: genuine partner 8e-6 (paper) and 1.1e-5 rad (real) away, only to 2e-11; refined in joint
#: space both are exact (1e-16), the midpoint between them is not (1e-11), and the reference,
#: refined as well, has the same rows.
STRETCH_AND_AXIS_1E5 = {
    'paper': [-2.045002043499493, 1.6614182906218424, -1.3231149675460234, 2.527191879197564,
              -0.1435486433343276, -0.43670476656484203],
    'real': [-2.045002043499493, 1.6878304673277114, -1.2679114584199251, 2.527191879197564,
             -0.1435486433343276, -0.43670476656484203],
}


@pytest.mark.parametrize('name', sorted(GEOMETRIES))
def test_stretch_with_c_1e5_from_axis_is_exact_after_refinement(name):
    model = geometry(name)
    theta = np.array(STRETCH_AND_AXIS_1E5[name])
    assert centre_distance(model, theta) == pytest.approx(1e-5, rel=1e-6)
    assert judge(model, theta) == []
    T = model.fk(model.theta_to_q(theta))
    pe, oe = pose_errors(model.fk(model.ik_all(T, within_limits=False)), T)
    assert np.all(pe + oe < 1e-14)


@pytest.mark.parametrize('name', sorted(GEOMETRIES))
def test_stretch_and_axis_at_once(name):
    """
    Full stretch with C near axis 1 at once (codimension 2) is exact.

    The reduction to theta6 alone missed the source of 2 of these 4 poses per arm (and
    returned no row at all for one); the joint-space search from the double-singular
    configurations (``kinematics.stretch_on_axis``) finds it, and the reference's own
    search (``reference_ik._stretch_axis_search``) agrees.
    """
    model = geometry(name)
    rng = np.random.default_rng(4)
    bad = []
    for offset, phi in ((1e-9, 1e-9), (1e-5, 0.0), (1e-5, 1e-9), (1e-3, 1e-9)):
        theta = stretch_on_axis(model, rng, offset, phi)
        assert centre_distance(model, theta) == pytest.approx(offset, abs=1e-14)
        bad += judge(model, theta)
    assert bad == []


#: Defective poses of test_stretch_and_axis_family (of 20 per arm), as measured; without the
#: joint-space search, 12 and 12. The reference's rows are taken to the exact roots
#: (``reference_ik.polish``, at 40 digits): refined in double precision only, they stopped up
#: to 1e-4 rad from a root along the curved valley of solutions to rounding there, and 3 of
#: the 4 defects of each arm were that alone. One of each was a root ik_all missed (fixed:
#: test_axis_search_closes_a_tangency_gap_inside_a_grid_cell), and one a root next to a
#: tangency where f is steep to rounding (fixed: test_axis_search_takes_a_root_closed_to_rounding).
#: The last (real arm), at C 1e-9 m from axis 1 with the elbow 1e-7 rad past stretch, a
#: pair of roots 5.4e-5 rad apart in one valley kept as one row, matches since the partner
#: across the fold is predicted (stretch_on_axis._partner_step).
STRETCH_AND_AXIS_DEFECTS = {'paper': 0, 'real': 0}


@pytest.mark.parametrize('name', sorted(GEOMETRIES))
def test_stretch_and_axis_family(name):
    """
    Judge full stretch with C near axis 1 at once, over the family's offsets.

    C 0, 1e-12, 1e-9, 1e-7 and 1e-5 m from the axis, with the elbow 0, 1e-9, -1e-7 and
    1e-5 rad from full stretch.
    """
    model = geometry(name)
    rng = np.random.default_rng(12)
    defects = {}
    for offset in OFFSETS:
        for phi in (0.0, 1e-9, -1e-7, 1e-5):
            theta = stretch_on_axis(model, rng, offset * rng.choice([-1.0, 1.0]), phi)
            bad = judge(model, theta)
            if bad:
                defects[(offset, phi)] = bad
    assert len(defects) <= STRETCH_AND_AXIS_DEFECTS[name], defects


#: DH angles at full stretch (elbow 1e-9 rad) with C 1e-5 m from axis 1: ik_all returned no
#: row at all (paper) or two rows the reference did not have (real; the reference had none).
#: The source's partner across the fold lies 1.4e-6 (paper) and 1.9e-6 rad (real) away.
STRETCH_AND_AXIS_NO_ROWS = {
    'paper': [1.815505770232301, -1.6614182911632889, -1.3231149665460233, 2.9463921145413323,
              2.6956522960000155, -2.025117209535365],
    'real': [1.815505770232301, -1.6878304678497127, -1.267911457419925, 2.9463921145413323,
             2.6956522960000155, -2.025117209535365],
}


@pytest.mark.parametrize('compiled', [True, False], ids=['kernels', 'numpy'])
@pytest.mark.parametrize('name', sorted(GEOMETRIES))
def test_stretch_and_axis_source_and_partner(monkeypatch, name, compiled):
    model = geometry(name)
    theta = np.array(STRETCH_AND_AXIS_NO_ROWS[name])
    assert centre_distance(model, theta) == pytest.approx(1e-5, rel=1e-6)
    q = model.theta_to_q(theta)
    T = model.fk(q)
    monkeypatch.setattr(kernels, 'ENABLED', compiled)
    S = model.ik_all(T, within_limits=False)
    gaps = np.sort(np.max(np.abs(wrap(S - q)), axis=1))
    assert gaps[0] < 1e-8
    assert 1e-6 < gaps[1] < 3e-6
    pe, oe = pose_errors(model.fk(S), T)
    assert np.all(pe + oe < 1e-14)


def axis_roots_found(monkeypatch, model, T, theta1, width):
    """
    Check that both paths find the reference's roots within ``width`` of ``theta1`` (rad).

    Each root must be within SINGULAR_Q_TOL of a row of ``ik_all`` on the kernels and on the
    numpy path, and every row FK-verified. :return: those reference rows (k, 6), in q.
    """
    ref = reference_solutions(model, T, singular=True)
    there = model.theta_to_q(ref[np.abs(wrap(ref[:, 0] - theta1)) < width])
    for compiled in (True, False):
        monkeypatch.setattr(kernels, 'ENABLED', compiled)
        S = model.ik_all(T, within_limits=False)
        assert all(near(S, r) <= SINGULAR_Q_TOL for r in there), compiled
        pe, oe = pose_errors(model.fk(S), T)
        assert np.all(pe <= FK_TOL) and np.all(oe <= FK_TOL)
    return there


#: DH angles with C 1e-7 m from axis 1 and the elbow 1e-7 rad past full stretch, a pose of
#: test_stretch_and_axis_family. Near theta1 = 2.012 an axis-search row ends inside one
#: grid cell at a tangency (the plane of theta1 stops cutting C's circle) whose gap closes
#: again before the cell's far end, where the arm is out of reach: neither the tangency nor
#: the reach boundary was closed, and ik_all missed one root there (paper) or two (real).
TANGENCY_GAP_IN_A_CELL = {
    'paper': [1.8509722876930796, -1.661424234355082, -1.3231150675460235, 1.7309922044717005,
              -1.3009563723950943, -2.1983003045830327],
    'real': [1.8509722876930796, -1.687838175362385, -1.2679115584199252, 1.7309922044717005,
             -1.3009563723950943, -2.1983003045830327],
}


@pytest.mark.parametrize('name', sorted(GEOMETRIES))
def test_axis_search_closes_a_tangency_gap_inside_a_grid_cell(monkeypatch, name):
    model = geometry(name)
    theta = np.array(TANGENCY_GAP_IN_A_CELL[name])
    assert centre_distance(model, theta) == pytest.approx(1e-7, rel=1e-6)
    q = model.theta_to_q(theta)
    T = model.fk(q)
    assert len(axis_roots_found(monkeypatch, model, T, 2.012, 0.01)) >= 2


#: DH angles (paper arm) with C 1e-3 m from axis 1 and the elbow 1e-4 rad past full stretch.
#: theta1's plane touches C's circle 1.8e-4 rad before the arm stops reaching along the
#: other root, inside one grid cell: no grid column saw that root defined, its reach
#: boundary was never searched, and ik_all and ik missed the source (the nearest row 0.27 rad
#: away). Found by a hunt over fresh seeds of stretch_on_axis.
TANGENCY_THEN_REACH_IN_A_CELL = [-1.4297835170859188, 1.6620843569663528, -1.3232149675460234,
                                 -1.5679262746584708, 3.0070610596421252, -2.490625932827241]


def test_axis_search_follows_the_other_root_from_a_tangency_to_the_reach(monkeypatch):
    model = geometry('paper')
    theta = np.array(TANGENCY_THEN_REACH_IN_A_CELL)
    assert centre_distance(model, theta) == pytest.approx(1e-3, rel=1e-6)
    q = model.theta_to_q(theta)
    T = model.fk(q)
    for compiled in (True, False):
        monkeypatch.setattr(kernels, 'ENABLED', compiled)
        assert near(model.ik_all(T, within_limits=False), q) < 1e-9, compiled
    monkeypatch.setattr(kernels, 'ENABLED', True)
    assert judge(model, theta) == []


#: DH angles (paper arm) with C 1e-5 m from axis 1 and the elbow 1e-9 rad from full stretch
#: (a pose of stretch_on_axis). A root at theta1 -0.31878 (C 3.0e-3 m from the axis) lies on
#: a sliver of one closed-form root's row: between a tangency (where the row of the other
#: root ends) and the point where its theta6 leaves the window of the axis search, inside
#: one grid cell, so neither column sees it. With that window at 3 mm the numpy path missed
#: the root (0.095 rad from every row); the kernels' theta6 search happened to find it.
SLIVER_AT_A_TANGENCY = [0.19283884352309677, 1.661418290080396, -1.3231149665460233,
                        2.0546917507000995, -1.45340452966609, -1.943479820059879]


def test_axis_search_brackets_the_other_roots_sliver_at_a_tangency(monkeypatch):
    model = geometry('paper')
    theta = np.array(SLIVER_AT_A_TANGENCY)
    assert centre_distance(model, theta) == pytest.approx(1e-5, rel=1e-6)
    T = model.fk(model.theta_to_q(theta))
    there = axis_roots_found(monkeypatch, model, T, -0.31878, 1e-4)
    assert len(there) == 1
    # The axis search alone has it, on the kernels as well.
    from test_enumeration import axis_grid
    params, P, lo, hi, f = axis_grid(model, T)
    rows, branch = np.empty((enumeration._CAP_RAW, 6)), np.empty((enumeration._CAP_RAW, 2))
    n = enumeration._scan_axis(params, P, lo, hi, f, rows, branch, 0)
    assert n >= 1                                      # rows, not HANDOFF
    assert near(model.theta_to_q(rows[:n]), there[0]) <= SINGULAR_Q_TOL


#: DH angles (paper arm) with C 1e-9 m from axis 1 and theta5 = 0. Three roots lie 0.007
#: rad apart in theta1, and theta1's plane stops cutting C's circle for 3.5e-5 rad between
#: two of them, inside one grid cell whose columns are both defined. One row changes sign
#: across that cell, but its root sits 5e-6 rad past the gap, and the bracket's Illinois
#: ended in the gap: ik_all missed the root (its nearest row 7.3e-3 rad away). Found by a
#: hunt over fresh seeds of the axis family.
BRACKET_ACROSS_A_TANGENCY_GAP = [1.3444521050620306, 2.0308614124274014, -1.9936085694856613,
                                 -1.5634842051813007, 0.0, 0.9748689781872137]


def test_axis_search_splits_a_bracket_across_a_tangency_gap(monkeypatch):
    model = geometry('paper')
    theta = np.array(BRACKET_ACROSS_A_TANGENCY_GAP)
    assert centre_distance(model, theta) < 2e-9
    q = model.theta_to_q(theta)
    T = model.fk(q)
    assert len(axis_roots_found(monkeypatch, model, T, 1.337, 0.01)) == 3
    monkeypatch.setattr(kernels, 'ENABLED', True)
    assert judge(model, theta) == []


#: DH angles (paper arm) with C 1e-7 m from axis 1 and theta5 = pi. Three roots lie 0.008 rad
#: apart in theta1; the middle one (theta4 = -pi/2) sits at the edge of a tangency gap 2e-4
#: rad wide, which lies whole inside one grid cell: every row is defined at both of its
#: columns and none changes sign across it, so no bracket and no end saw the root (its
#: nearest row 8e-3 rad away). Found by a hunt over fresh seeds of the axis family.
WHOLE_GAP_IN_A_CELL = [-2.51457084929285, 2.3830275169287445, -2.599371745402273,
                       -1.5789289558845838, 3.141592653589793, -1.1459085808300369]
#: theta1 (rad) of its middle root, at the edge of the gap.
WHOLE_GAP_MIDDLE_ROOT = -2.50604274


def test_axis_search_brackets_both_sides_of_a_gap_inside_a_cell(monkeypatch):
    model = geometry('paper')
    theta = np.array(WHOLE_GAP_IN_A_CELL)
    assert centre_distance(model, theta) == pytest.approx(1e-7, rel=1e-6)
    q = model.theta_to_q(theta)
    T = model.fk(q)
    assert len(axis_roots_found(monkeypatch, model, T, WHOLE_GAP_MIDDLE_ROOT, 0.012)) == 3
    monkeypatch.setattr(kernels, 'ENABLED', True)
    assert judge(model, theta) == []


@pytest.mark.parametrize('shift', [0.0, -1e-4, 2e-3])
def test_axis_search_wraps_at_theta1_pi(monkeypatch, shift):
    """
    WHOLE_GAP_IN_A_CELL turned about axis 1 so that its gap falls at theta1 = +-pi.

    The theta1 grid's first and last columns are the same point: a local maximum of |ratio|
    or minimum of |f| there has its neighbours on both ends of the grid. Before the grid
    was searched as periodic, each of these shifts missed the middle root on both paths.
    """
    model = geometry('paper')
    theta = np.array(WHOLE_GAP_IN_A_CELL)
    turn = -math.pi - WHOLE_GAP_MIDDLE_ROOT + shift
    theta[0] = wrap(theta[0] + turn)
    T = model.fk(model.theta_to_q(theta))
    assert len(axis_roots_found(monkeypatch, model, T, -math.pi + shift, 0.012)) == 3
    monkeypatch.setattr(kernels, 'ENABLED', True)
    assert judge(model, theta) == []


def elbow_angle(model, theta):
    """Return the elbow angle phi = theta3 + beta (rad) of DH angles: 0 at full stretch."""
    return float(theta[2]) + _forearm(model)[1]


#: DH angles (paper arm) with C 1e-3 m from axis 1 and the elbow 1e-5 rad from full stretch
#: (a pose of stretch_on_axis turned about axis 1, found by a hunt comparing ik_all of a
#: pose with that of the pose turned). Along one axis-search root K rises to 1 + 1.3e-9 and
#: falls again: at its reach boundary near theta1 = 0.0891 |K| is within 1e-12 of 1 for
#: 1e-6 rad, and the slope read there was 0, so the boundary was not searched and ik_all
#: missed the source and its partner (2e-5 rad apart) on both paths.
FLAT_REACH_BOUNDARY = [0.08910818331863801, -1.6608239337707893, -1.3231049675460234,
                       0.0013733964732565163, -0.7782568180739049, -2.583517882950413]


def test_axis_search_reads_the_slope_at_a_flat_reach_boundary(monkeypatch):
    model = geometry('paper')
    theta = np.array(FLAT_REACH_BOUNDARY)
    assert centre_distance(model, theta) == pytest.approx(1e-3, rel=1e-6)
    assert elbow_angle(model, theta) == pytest.approx(1e-5, rel=1e-6)
    T = model.fk(model.theta_to_q(theta))
    assert len(axis_roots_found(monkeypatch, model, T, 0.08911, 1e-4)) == 2
    monkeypatch.setattr(kernels, 'ENABLED', True)
    assert judge(model, theta) == []


#: DH angles (paper arm) with C 1e-3 m from axis 1 and the elbow 1e-7 rad past full stretch
#: (found as FLAT_REACH_BOUNDARY was). Inside one grid cell an axis-search row's root
#: stops reaching (theta1 2.6364) and then its plane stops cutting C's circle (the
#: tangency, 3e-3 rad on): the far column is undefined, so no pair of columns saw the reach
#: boundary, and ik_all missed the source (0.044 rad from every row) on both paths.
REACH_BEFORE_A_TANGENCY = [2.6363805946413947, 1.660818573450908, -1.3231150675460235,
                           -1.5821309256170362, 2.170893329649304, -1.84052731487122]


def test_axis_search_finds_a_reach_boundary_before_a_rows_end(monkeypatch):
    model = geometry('paper')
    theta = np.array(REACH_BEFORE_A_TANGENCY)
    assert centre_distance(model, theta) == pytest.approx(1e-3, rel=1e-6)
    assert elbow_angle(model, theta) == pytest.approx(-1e-7, rel=1e-3)
    T = model.fk(model.theta_to_q(theta))
    assert len(axis_roots_found(monkeypatch, model, T, 2.63638, 1e-4)) == 1
    monkeypatch.setattr(kernels, 'ENABLED', True)
    assert judge(model, theta) == []


#: DH angles (real arm) with C 1e-3 m from axis 1 and the elbow at full stretch exactly, and
#: the turn (rad) about axis 1 of the pose the hunt that found FLAT_REACH_BOUNDARY built from
#: them (Rz(turn) @ fk: the rounding of that product matters). The root at the reach
#: boundary sits at elbow angle psi = 0, the middle point of the kernels' psi grid, whose f
#: (1e-16) is taken from the mirror placement; evaluated afresh it had the other sign, the
#: bracket closed on its far end, and the kernels missed the root (the numpy path found it).
EXACT_STRETCH_AT_PSI_ZERO = ([1.8698410802373289, 1.6870544795222375, -1.2679114584199251,
                              1.3938735377388562, 0.44596390647006867, 1.7497990233368235],
                             1.9931497176962054)


def test_reach_boundary_takes_a_root_at_the_middle_of_its_psi_grid(monkeypatch):
    model = geometry('real')
    theta, turn = EXACT_STRETCH_AT_PSI_ZERO
    theta = np.array(theta)
    assert centre_distance(model, theta) == pytest.approx(1e-3, rel=1e-6)
    assert elbow_angle(model, theta) == 0.0
    T = turned(model, model.fk(model.theta_to_q(theta)), turn, spin=False)
    theta[0] = wrap(theta[0] + turn)
    assert len(axis_roots_found(monkeypatch, model, T, float(theta[0]), 1e-4)) == 1
    monkeypatch.setattr(kernels, 'ENABLED', True)
    assert judge(model, theta, T=T) == []


#: DH angles (real arm) with C on axis 1 and the elbow 1e-7 rad past full stretch, a pose of
#: test_stretch_and_axis_family. C's circle passes through the axis, and the plane of
#: theta1 = -0.23537 is tangent to it there. One root, 2.3e-6 rad from that tangency in
#: theta1, has the elbow 5.8e-4 rad from stretch: f is so steep there that neighbouring
#: floats of theta1 give f of -1.2e-9 and +5.5e-10, and the bracket's Illinois ended on one
#: above the 1e-9 a closed point must reach. ik_all missed the root (0.031 rad from every
#: row).
ROOT_CLOSED_TO_ROUNDING = [-0.29143850166150154, -1.6878382537486312, -1.2679115584199252,
                           -1.5156859466096826, -1.9610436418255088, 1.0713489052994616]


def test_axis_search_takes_a_root_closed_to_rounding(monkeypatch):
    model = geometry('real')
    theta = np.array(ROOT_CLOSED_TO_ROUNDING)
    assert centre_distance(model, theta) < 1e-15
    q = model.theta_to_q(theta)
    T = model.fk(q)
    assert len(axis_roots_found(monkeypatch, model, T, -0.23537, 1e-3)) == 1
    monkeypatch.setattr(kernels, 'ENABLED', True)
    assert judge(model, theta) == []


#: DH angles (paper arm) with C 1e-7 m from axis 1 and the elbow 1e-7 rad before full
#: stretch, 1e-9 rad of theta5's phi (a pose of a hunt over stretch_on_axis). Near
#: theta1 = -0.686 the plane of theta1 nearly touches C's circle, so theta6 turns about 100
#: times as fast as theta1, and one row's theta6 leaves its window inside a grid cell. The
#: row changes sign in that cell, past the last column where it is defined: no bracket and
#: no end saw the root (0.023 rad from every row).
WINDOW_END_IN_A_CELL = [-0.701657399490395, -1.6614244091275532, -1.3231149685460235,
                        1.5863016381622952, 1.5520216206261424, -1.2972687931184697]


def test_axis_search_brackets_a_row_up_to_its_window_end(monkeypatch):
    model = geometry('paper')
    theta = np.array(WINDOW_END_IN_A_CELL)
    assert centre_distance(model, theta) == pytest.approx(1e-7, rel=1e-6)
    q = model.theta_to_q(theta)
    T = model.fk(q)
    assert len(axis_roots_found(monkeypatch, model, T, -0.686, 1e-3)) == 1
    monkeypatch.setattr(kernels, 'ENABLED', True)
    assert judge(model, theta) == []


#: DH angles (paper arm) with C on axis 1 and the elbow 1e-12 rad before full stretch (a
#: pose of a hunt over stretch_on_axis). Two roots 1.4e-3 rad apart in theta1 near
#: theta1 = -1.7655, the elbow 0.025 rad from stretch, lie in one grid cell whose columns
#: have f of one sign; the cell's left column is the row's last defined one (the arm is out
#: of reach beyond), so the local minimum of |f| there was not resampled and ik_all missed
#: both (0.26 rad from every row).
DIP_NEXT_TO_A_ROW_END = [-2.031487371799563, -1.6614243490849634, -1.3231149675460234,
                         -1.3123496081165062, 0.4710381492662541, 2.108832960277746]


def test_axis_search_resamples_a_dip_next_to_a_row_end(monkeypatch):
    model = geometry('paper')
    theta = np.array(DIP_NEXT_TO_A_ROW_END)
    assert centre_distance(model, theta) < 1e-11
    q = model.theta_to_q(theta)
    T = model.fk(q)
    assert len(axis_roots_found(monkeypatch, model, T, -1.7655, 2e-3)) == 2


#: The ten reproductions of the 2026-12-22 hunt over stretch_on_axis and the axis family
#: (DH angles), less the one fixed at once: (arm, theta). All have the elbow within 1e-5 rad
#: of full stretch with C within 1e-7 m of axis 1, or C 1e-9 m from the axis with theta5 = 0.
HUNT_REPRODUCTIONS = [
    ('paper', DIP_NEXT_TO_A_ROW_END),
    ('paper', [-0.08550198174664603, -1.6614297635488804, -1.3231049675460234,
               1.6293665235624522, 1.8210250060105544, 1.6614453135174623]),
    ('paper', WINDOW_END_IN_A_CELL),
    ('paper', [1.3444521050620306, 2.0308614124274014, -1.9936085694856613,
               -1.5634842051813007, 0.0, 0.9748689781872137]),
    ('paper', [-2.5697725068316153, 1.6614244032295973, -1.3231150675460235,
               1.585115583085786, -0.3476050925868601, -3.067006467582393]),
    ('paper', [-1.6293681532834312, 1.661424402623145, -1.3231150675460235,
               -1.7007468390434282, 3.0331902492146217, -3.0891384335262337]),
    ('real', [-0.11613699097607455, -1.6878382545324937, -1.2679115584199252,
              -1.2269732537820157, 1.8953013999703723, -1.6758493271750872]),
    ('real', [-3.0022263251789547, -1.6878383581480971, -1.267911358419925,
              -1.389648563960998, 0.532489332876783, 2.680216195530919]),
    ('real', [0.8038782412856733, -1.6878382537486312, -1.2679115584199252,
              1.577397976316548, 3.0109823469876194, 3.134789603885193]),
]
#: Judged on the kernels, as measured: the first still misses one root of a close triple
#: (1.7e-5 rad apart, C on axis 1 at full stretch), the fifth two roots (2.1e-4 rad from the
#: nearest row), and the last two keep a close pair or a valley's rows differently from the
#: reference. The rest pass.
HUNT_REPRODUCTION_DEFECTS = 4


def test_hunt_reproductions():
    defects = {}
    for i, (name, theta) in enumerate(HUNT_REPRODUCTIONS):
        bad = judge(geometry(name), np.array(theta))
        if bad:
            defects[i] = bad
    assert len(defects) <= HUNT_REPRODUCTION_DEFECTS, defects


#: A fold pose (paper geometry, elbow 0..1e-12 rad from the fold; DH angles) whose solutions
#: include a close pair 5.9e-6 rad apart. Telling the pair from one solution (``one_curve``)
#: converges from their midpoint; that convergence stops at ``_ONE_CURVE_TRIALS`` trials,
#: and the pair must still come out as two rows.
CLOSE_PAIR_AT_A_FOLD = [2.551605779755808, 2.5756140781418955, 1.8184776850437696,
                        -0.00653186545053952, 1.707142758486011, 0.4243702180922351]


def test_a_close_pair_at_a_fold_stays_two_rows():
    model = geometry('paper')
    theta = np.array(CLOSE_PAIR_AT_A_FOLD)
    assert judge(model, theta) == []
    S = model.ik_all(model.fk(model.theta_to_q(theta)), within_limits=False)
    gaps = np.abs((S[:, None] - S[None] + math.pi) % (2.0 * math.pi) - math.pi).max(axis=-1)
    np.fill_diagonal(gaps, math.inf)
    assert 1e-6 < gaps.min() < 1e-5            # the pair, kept as two rows


@pytest.mark.parametrize('name', sorted(GEOMETRIES))
def test_converge_takes_a_seed_near_full_stretch_to_the_solution(name):
    """
    Converge from 1e-5 rad off a solution 1e-9 rad from full stretch, where J is singular.

    kernels.converge lands on the solution, exact to rounding; null_direction is J's null
    vector there.
    """
    model = geometry(name)
    rng = np.random.default_rng(8)
    params = model._kernel_params
    for _ in range(5):
        theta = elbow_at(model, rng, 1e-9)
        q = model.theta_to_q(theta)
        T = np.ascontiguousarray(model.fk(q))
        P = flange_floats(model, T)
        x = q + rng.uniform(-1e-5, 1e-5, 6)
        pe, oe = kernels.converge(params, P, T, x, 0.5)
        assert pe + oe < 1e-14
        assert np.max(np.abs(x - q)) < 1e-6
        n = np.empty(6)
        kernels.null_direction(params, P, q, n)
        J = jacobian(model, theta)[0] * model.joint_sign
        smallest = np.linalg.svd(J)[2][-1]
        assert np.linalg.norm(n) == pytest.approx(1.0, abs=1e-12)
        assert abs(n @ smallest) > 1.0 - 1e-9


def flange_floats(model, T):
    """Return the kernels' flange pose floats (12,) of tool pose T."""
    P = np.empty(12)
    kernels.flange_floats(model._kernel_params, np.ascontiguousarray(model._flange_pose(T)), P)
    return P


def double_singular_start(model, rng):
    """Return an exact stretch-on-axis configuration q0 (6,) and J's null direction v there."""
    q0 = model.theta_to_q(stretch_on_axis(model, rng, 0.0, 0.0))
    v = np.empty(6)
    kernels.null_direction(model._kernel_params, flange_floats(model, model.fk(q0)), q0.copy(),
                           v, axis_search.FOLD_SHIFT)
    return q0, v


@pytest.mark.parametrize('name', sorted(GEOMETRIES))
def test_fold_predictions_from_a_double_singular_seed(name):
    """
    From an exact stretch-on-axis configuration q0, the two predictions meet both solutions.

    The pose is made at q1 = q0 + s v, s along J's null direction v at q0. The second-order
    model (stretch_on_axis._across_the_fold) puts one prediction within 0.1 s^2 of q1, and
    converge takes it to q1; the other lands on the partner across the fold, within 0.2 s^2
    of q0 - s v.
    """
    model = geometry(name)
    rng = np.random.default_rng(3)
    params = model._kernel_params
    for _ in range(5):
        q0, v = double_singular_start(model, rng)
        for s in (1e-3, 1e-2):
            q1 = q0 + s * v
            T1 = np.ascontiguousarray(model.fk(q1))
            P1 = flange_floats(model, T1)
            out = np.empty((2, 6))
            assert axis_search._across_the_fold(params, P1, q0.copy(), out) == 2
            near = int(np.argmin(np.abs(out - q1).max(axis=1)))
            assert np.abs(out[near] - q1).max() <= 0.1 * s * s
            x, y = out[near].copy(), out[1 - near].copy()
            assert sum(kernels.converge(params, P1, T1, x, 0.5)) < 1e-14
            assert np.abs(x - q1).max() < 1e-9
            assert sum(kernels.converge(params, P1, T1, y, 0.5)) < 1e-14
            assert np.abs(y - (q0 - s * v)).max() <= 0.2 * s * s


@pytest.mark.parametrize('name', sorted(GEOMETRIES))
def test_partner_step_predicts_the_partner_across_the_fold(name):
    """
    From one solution of a close pair across the fold, the partner is predicted along v.

    The pose is made at q1 = q0 + s v (q0 an exact stretch-on-axis configuration, v J's null
    direction there); its partner lies at q0 - s v to second order. From q1 and J's null
    direction at q1, stretch_on_axis._partner_step predicts the partner's step (about -2 s):
    measured within 1e-5..4e-2 of 2 s of it (1e-3 at s >= 1e-5).
    """
    model = geometry(name)
    rng = np.random.default_rng(3)
    params = model._kernel_params
    for _ in range(5):
        q0, v = double_singular_start(model, rng)
        for s, bound in ((1e-6, 0.1), (1e-5, 1e-2), (1e-4, 1e-2)):
            q1 = q0 + s * v
            P1 = flange_floats(model, model.fk(q1))
            v1 = np.empty(6)
            assert kernels.null_direction(params, P1, q1.copy(), v1) < axis_search.PARTNER_BELOW
            step = axis_search._partner_step(params, P1, q1.copy(), v1)
            assert np.abs(q1 + step * v1 - (q0 - s * v)).max() <= bound * 2.0 * s


def test_fold_helpers():
    """_solve6 agrees with numpy and refuses a nearly singular M; _drop_stalled compacts."""
    rng = np.random.default_rng(4)
    for _ in range(20):
        M, b = rng.normal(size=(6, 6)), rng.normal(size=6)
        x = b.copy()
        assert axis_search._solve6(M.copy(), x)
        np.testing.assert_allclose(M @ x, b, atol=1e-10)
    M[:, 5] = M[:, 4] * (1.0 + 1e-14)
    assert not axis_search._solve6(M.copy(), b.copy())
    # Rows 2.. are the search's: row 3 stalled 5e-5 from row 2 (dropped), row 5 stalled far
    # from every clean row (kept), row 4 clean; rows 0 and 1 (the reduction's) do not count.
    theta = rng.uniform(-3.0, 3.0, size=(6, 6))
    theta[3] = theta[2] + 5e-5
    theta[1] = theta[5] + 1e-6
    branch = np.arange(12, dtype=float).reshape(6, 2)
    stalled = np.array([False, True, False, True, False])
    rows, branches = theta.copy(), branch.copy()
    assert axis_search._drop_stalled(rows, branches, 2, 6, stalled) == 5
    np.testing.assert_array_equal(rows[:5], theta[[0, 1, 2, 4, 5]])
    np.testing.assert_array_equal(branches[:5], branch[[0, 1, 2, 4, 5]])
