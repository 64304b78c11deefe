"""
The compiled warm-path kernels (``kinematics.kernels``).

- compiled and plain-Python kernels (a child process with MA1400_IK_NO_JIT=1) agree on a few
  hundred poses of both arms, to 1e-12;
- ``ik`` and ``ik_path`` give the answers of the code the kernels replace (the model's own
  Python/numpy warm path, run with ``kernels.ENABLED = False``) on seeded random poses;
- the disk cache works when the package directory is read-only.
"""

import os
import pathlib
import shutil
import subprocess
import sys
import tempfile
import textwrap

from conftest import random_q_within_limits
from ma1400_ik.demo import seam
from ma1400_ik.kinematics import kernels, RobotModel
from ma1400_ik.kinematics.transforms import make_transform, rpy_to_matrix
import numpy as np
import pytest

#: Compiled and uncompiled kernels, and kernel and Python paths, agree to this (rad, m).
AGREE_TOL = 1e-12
#: Answers found by enumeration agree to this (rad). Both paths polish each root of g to
#: rounding, but the branch scans close their brackets at |f_b| <= 1e-14, and near full
#: stretch or theta5 = 0 a root is ill-conditioned in q, so two evaluation orders can stop
#: apart (measured: 4.1e-13 over 4000 random poses, 1.5e-11 on the singular families);
#: both are FK-verified.
ENUM_AGREE_TOL = 1e-10
#: The directory holding the ma1400_ik package this process imports.
PACKAGE_ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(
    kernels.__file__))))
#: Columns of the kernel outputs that are codes (warm_solve, certificate, is_rigid).
CODE_COLUMNS = [28, 41, 42]
#: Columns that are difference quotients over h = 1e-7 rad (f_b' estimates): a one-ulp
#: difference of f_b (libm's and Python's hypot differ so) moves them by ~1e-9, relatively.
SLOPE_COLUMNS = [17, 27]
SLOPE_RTOL = 1e-7
ARMS = ('ma1400', 'wu2015')

needs_jit = pytest.mark.skipif(not kernels.JIT, reason='kernels not compiled (numba missing '
                               'or MA1400_IK_NO_JIT=1): nothing to compare')


def tooled_model(name):
    """Build a built-in arm with a tool and a base frame: the kernels' non-plain FK."""
    m = RobotModel.builtin(name)
    return RobotModel(m.dh, m.joint_names, m.qlim, m.joint_sign, m.joint_offset,
                      make_transform([0.01, -0.02, 0.15], rpy_to_matrix(0.1, -0.2, 0.3)),
                      make_transform([0.5, 0.2, 0.1], rpy_to_matrix(0.0, 0.05, 1.2)),
                      m.home, m.tolerance)


def build(name, tooled):
    return tooled_model(name) if tooled else RobotModel.builtin(name)


# Kernel inputs and outputs, computed the same way here (compiled) and in the child (plain).
_KERNEL_CASES = textwrap.dedent("""
    import numpy as np
    from ma1400_ik.kinematics import kernels, RobotModel
    from ma1400_ik.kinematics.transforms import make_transform, rpy_to_matrix


    def kernel_outputs(model, n, seed):
        rng = np.random.default_rng(seed)
        lo, hi = model.qlim[:, 0], model.qlim[:, 1]
        Q = lo + (hi - lo) * rng.uniform(size=(n, 6))
        Ts = np.ascontiguousarray(model.fk(Q))
        seeds = Q + rng.uniform(-0.3, 0.3, size=Q.shape)
        prm = model._kernel_params
        rows = []
        for i in range(n):
            P = np.empty(12)
            F = model._flange_pose(Ts[i])
            kernels.flange_floats(prm, F, P)
            th = model.q_to_theta(seeds[i])
            s, e = kernels.arm_branch(prm, th[1], th[2])
            theta = np.empty(6)
            f, K = kernels.branch_angles(prm, P, th[5], s, e, theta)
            t6, f6, it, slope = kernels.local_solve(prm, P, th[5], s, e, 12)
            q, out = np.zeros(6), np.zeros(4)
            code = kernels.warm_solve(prm, F, Ts[i], seeds[i], q, out)
            pe, oe = kernels.fk_residual(prm, seeds[i], Ts[i])
            cert = kernels.locally_unique(prm, P, t6, s, e, K, 0.05, slope) if abs(K) <= 1 else -1
            rows.append(np.concatenate([
                P, [s, e, kernels.branch_value(prm, P, th[5], s, e), f, K],
                [kernels.branch_slope(prm, P, th[5], s, e)], theta, [t6, f6, it, slope],
                [code], q, out, [pe, oe, cert, kernels.is_rigid(Ts[i])]]))
        Qp, ok = np.full((n, 6), np.nan), np.zeros(n, dtype=bool)
        prev = seeds[0].copy()
        Fs = np.ascontiguousarray(model._flange_pose(Ts))
        stop = kernels.path_chain(prm, Fs, Ts, 0, prev, np.inf, Qp, ok)
        return np.array(rows), Qp, ok, stop
""")


def _kernel_outputs(model, n, seed):
    namespace = {}
    exec(_KERNEL_CASES, namespace)
    return namespace['kernel_outputs'](model, n, seed)


@needs_jit
@pytest.mark.parametrize('tooled', [False, True], ids=['plain', 'tool_and_base'])
def test_compiled_kernels_match_plain_python(tmp_path, tooled):
    out = tmp_path / 'plain.npz'
    child = _KERNEL_CASES + textwrap.dedent("""
        import sys
        sys.path.insert(0, %r)
        from test_kernels import build
        assert not kernels.JIT
        result = {}
        for name in %r:
            rows, Qp, ok, stop = kernel_outputs(build(name, %r), 150, 7)
            result[name + '_rows'], result[name + '_Q'] = rows, Qp
            result[name + '_ok'], result[name + '_stop'] = ok, stop
        np.savez(%r, **result)
    """) % (os.path.dirname(os.path.abspath(__file__)), ARMS, tooled, str(out))
    env = dict(os.environ, MA1400_IK_NO_JIT='1', PYTHONPATH=os.pathsep.join(
        [PACKAGE_ROOT, os.environ.get('PYTHONPATH', '')]))
    subprocess.run([sys.executable, '-c', child], env=env, check=True, timeout=600)
    plain = np.load(out)
    for name in ARMS:
        rows, Qp, ok, stop = _kernel_outputs(build(name, tooled), 150, 7)
        # The codes (warm_solve's, the certificate's, is_rigid's) must be identical.
        np.testing.assert_array_equal(rows[:, CODE_COLUMNS],
                                      plain[name + '_rows'][:, CODE_COLUMNS])
        values = [c for c in range(rows.shape[1]) if c not in SLOPE_COLUMNS]
        np.testing.assert_allclose(rows[:, values], plain[name + '_rows'][:, values], rtol=0.0,
                                   atol=AGREE_TOL)
        np.testing.assert_allclose(rows[:, SLOPE_COLUMNS], plain[name + '_rows'][:, SLOPE_COLUMNS],
                                   rtol=SLOPE_RTOL, atol=AGREE_TOL)
        np.testing.assert_array_equal(ok, plain[name + '_ok'])
        assert stop == plain[name + '_stop']
        np.testing.assert_allclose(Qp, plain[name + '_Q'], rtol=0.0, atol=AGREE_TOL)
        assert (rows[:, 28] == kernels.CERTIFIED).sum() > 30      # the warm case is exercised


WARM_MESSAGE = 'Solved by a warm start from the seed.'


def _same_result(a, b):
    """Compiled result a, Python result b: the same answer, by the same route where they can."""
    warm_or_enumerated = (a.message == WARM_MESSAGE
                          and b.message.startswith('Solved by enumerating'))
    if warm_or_enumerated:
        # The compiled warm path also certifies by g's roots near the seed
        # (enumeration.warm_nearest), where the Python path enumerates: the same solution.
        assert (a.success, a.status) == (b.success, b.status)
    else:
        assert ((a.success, a.status, a.message, a.iterations)
                == (b.success, b.status, b.message, b.iterations))
        assert (a.branch == b.branch)
    if a.success:
        tol = ENUM_AGREE_TOL if warm_or_enumerated or a.message.startswith(
            'Solved by enumerating') else AGREE_TOL
        np.testing.assert_allclose(a.q, b.q, rtol=0.0, atol=tol)
        assert abs(a.position_error - b.position_error) <= AGREE_TOL
        assert abs(a.orientation_error - b.orientation_error) <= AGREE_TOL


def _with_kernels(monkeypatch, enabled, fn):
    monkeypatch.setattr(kernels, 'ENABLED', enabled)
    try:
        return fn()
    finally:
        monkeypatch.setattr(kernels, 'ENABLED', True)


@pytest.mark.parametrize('tooled', [False, True], ids=['plain', 'tool_and_base'])
@pytest.mark.parametrize('name', ARMS)
def test_ik_answers_as_the_python_path(monkeypatch, name, tooled):
    model = build(name, tooled)
    rng = np.random.default_rng(11)
    n = 200
    Q = random_q_within_limits(model, rng, n)
    Ts = model.fk(Q)
    # Near seeds (certified), far ones (enumeration), a few invalid inputs.
    spread = np.where(np.arange(n) % 3 == 0, 0.6, 0.04)[:, None]
    seeds = Q + spread * rng.uniform(-1.0, 1.0, size=Q.shape)
    Ts[5, 0, 0] += 1e-3                                  # not rigid
    seeds[7, 2] = np.nan                                 # not finite
    steps = [None, 0.02, None, 0.5]

    def solve():
        return [model.ik(Ts[i], seeds[i], max_step=steps[i % 4]) for i in range(n)]

    ref = _with_kernels(monkeypatch, False, solve)
    got = solve()
    for a, b in zip(got, ref):
        _same_result(a, b)
    assert sum(r.message == 'Solved by a warm start from the seed.' for r in got) > 50
    assert {r.status for r in got} >= {'success', 'invalid_pose', 'invalid_seed',
                                       'no_continuous'}


@pytest.mark.parametrize('tooled', [False, True], ids=['plain', 'tool_and_base'])
@pytest.mark.parametrize('name', ARMS)
def test_ik_path_answers_as_the_python_path(monkeypatch, name, tooled):
    model = build(name, tooled)
    rng = np.random.default_rng(5)
    Ts = seam(model, 600, 600)
    # A random walk with jumps (uncertified poses, no_continuous), a non-rigid pose and a pose
    # out of reach, so the chain's fallback to ik() and its restart are exercised.
    q0 = random_q_within_limits(model, rng, 1)[0]
    walk = q0 + np.cumsum(rng.normal(0.0, 0.01, size=(400, 6)), axis=0)
    walk[200:] += rng.uniform(-0.4, 0.4, size=6)
    W = model.fk(walk)
    W[50, 1, 1] = np.nan
    W[90, :3, 3] = [5.0, 0.0, 0.0]
    cases = [(Ts, model.ik(Ts[0]).q, None), (Ts, model.ik(Ts[0]).q, 0.01), (W, walk[0], None),
             (W, walk[0], 0.2), (W, np.full(6, np.nan), None)]
    for P, seed, max_step in cases:
        Qr, okr = _with_kernels(monkeypatch, False,
                                lambda: model.ik_path(P, seed, max_step=max_step))
        Qk, okk = model.ik_path(P, seed, max_step=max_step)
        np.testing.assert_array_equal(okk, okr)
        np.testing.assert_allclose(Qk, Qr, rtol=0.0, atol=AGREE_TOL)    # NaN where not ok
    assert okk.sum() == 0 and okr.sum() == 0                              # the NaN seed


def test_wrap_is_the_fmod_expression_bit_for_bit():
    # kernels._wrap skips the fmod of pi - (pi - x) % (2 pi) within two turns; every value,
    # including zeros' signs and the ends of each shortcut's range, must be the expression's.
    two_pi = 2.0 * np.pi
    edges = [0.0, -0.0, np.pi, -np.pi, two_pi, -two_pi, 2 * two_pi, 3 * np.pi, -3 * np.pi,
             1e-300, -1e-300, 1e300, -1e300, np.inf, -np.inf]
    for y in (0.0, -0.0, two_pi, -two_pi, 2 * two_pi, -2 * two_pi):
        edges += [np.pi - y, np.pi - np.nextafter(y, -np.inf), np.pi - np.nextafter(y, np.inf)]
    x = np.concatenate([edges, np.random.default_rng(5).uniform(-30.0, 30.0, 20000)])
    got = np.array([kernels._wrap(v) for v in x])
    want = np.array([np.pi - (np.pi - v) % two_pi for v in x.tolist()])
    np.testing.assert_array_equal(got.view(np.int64)[np.isfinite(want)],
                                  want.view(np.int64)[np.isfinite(want)])
    assert np.isnan(got[~np.isfinite(want)]).all()


def test_warm_up_returns_and_the_switch_is_named():
    assert kernels.warm_up(RobotModel.builtin('wu2015')) >= 0.0
    assert kernels.main(['--bogus']) == 2


def test_the_cache_is_named_by_the_whole_source(tmp_path):
    # numba checks a cached kernel against its own file only: an edit of a kernel it calls,
    # in another file, must still give a fresh cache.
    source = os.path.dirname(os.path.abspath(kernels.__file__))
    copy = tmp_path / 'kinematics'
    shutil.copytree(source, copy, ignore=shutil.ignore_patterns('__pycache__'))
    assert kernels.source_key(str(copy)) == kernels.source_key()
    if kernels.JIT:
        assert os.path.basename(kernels.CACHE_DIR) == 'kernels-' + kernels.source_key()
    with open(copy / 'branch.py', 'a') as f:
        f.write('\n# an edit\n')
    assert kernels.source_key(str(copy)) != kernels.source_key()


_CACHE_PROBE = textwrap.dedent("""
    import numba
    import numpy as np
    from ma1400_ik.kinematics import kernels
    assert kernels.JIT
    T = np.eye(4)
    assert kernels.is_rigid(T)
    stats = kernels.is_rigid.stats
    print(numba.config.CACHE_DIR, sum(stats.cache_hits.values()),
          sum(stats.cache_misses.values()))
""")


@needs_jit
def test_cache_works_with_a_read_only_package():
    # Not pytest's tmp_path: its parent is private to this user, and the probe may run as
    # another one.
    tmp_path = pathlib.Path(tempfile.mkdtemp(prefix='ma1400_ik_ro_'))
    try:
        _check_read_only_cache(tmp_path)
    finally:
        for root, dirs, _ in os.walk(tmp_path):
            for d in dirs:
                os.chmod(os.path.join(root, d), 0o755)
        shutil.rmtree(tmp_path)


def _check_read_only_cache(tmp_path):
    ro = tmp_path / 'ro'
    shutil.copytree(os.path.join(PACKAGE_ROOT, 'ma1400_ik'), ro / 'ma1400_ik',
                    ignore=shutil.ignore_patterns('__pycache__'))
    cache_home = tmp_path / 'cache_home'
    cache_home.mkdir()
    for root, dirs, files in os.walk(ro):
        for d in dirs + files:
            os.chmod(os.path.join(root, d), 0o555 if d in dirs else 0o444)
    os.chmod(ro, 0o555)
    os.chmod(tmp_path, 0o755)
    os.chmod(cache_home, 0o777)
    command = [sys.executable, '-c', _CACHE_PROBE]
    if os.geteuid() == 0:
        # Root writes anywhere: run the probe as nobody so the copy is really read-only.
        setpriv = shutil.which('setpriv')
        if setpriv is None:
            pytest.skip('running as root without setpriv: cannot make a read-only package')
        command = [setpriv, '--reuid=65534', '--regid=65534', '--clear-groups'] + command
        # nobody must be able to run this interpreter and its numba: a checkout under a
        # private directory (mktemp -d makes mode 700) hides them, and then nothing here can
        # make the package read-only for the probe.
        reach = subprocess.run(command[:-2] + ['-c', 'import numba, numpy'],
                               capture_output=True, text=True, timeout=120, cwd='/')
        if reach.returncode != 0:
            pytest.skip('as root, the probe runs as nobody, who cannot read this venv (%s)'
                        % (reach.stderr.strip().splitlines() or ['?'])[-1])
    env = {k: v for k, v in os.environ.items() if k != 'NUMBA_CACHE_DIR'}
    env.update(PYTHONPATH=str(ro), XDG_CACHE_HOME=str(cache_home), HOME=str(cache_home),
               PYTHONDONTWRITEBYTECODE='1')
    env.pop('MA1400_IK_NO_JIT', None)
    runs = [subprocess.run(command, env=env, capture_output=True, text=True, timeout=600,
                           cwd=str(cache_home))
            for _ in range(2)]
    for r in runs:
        assert r.returncode == 0, r.stderr
    (dir1, hits1, misses1), (dir2, hits2, misses2) = [r.stdout.split() for r in runs]
    expected = os.path.join(str(cache_home), 'ma1400_ik', 'numba',
                            'kernels-' + kernels.source_key())
    assert dir1 == dir2 == expected
    assert (int(hits1), int(misses1)) == (0, 1)          # compiled and written to the cache
    assert (int(hits2), int(misses2)) == (1, 0)          # loaded from it
    assert any(f.endswith('.nbi') for _, _, files in os.walk(expected) for f in files)
    assert not any('__pycache__' in dirs for _, dirs, _ in os.walk(ro))
    # No writable cache anywhere: the kernels still compile and run, with a warning.
    locked = tmp_path / 'locked_home'
    locked.mkdir(mode=0o555)
    env.update(XDG_CACHE_HOME=str(locked), HOME=str(locked))
    r = subprocess.run(command, env=env, capture_output=True, text=True, timeout=600,
                       cwd=str(cache_home))
    assert r.returncode == 0, r.stderr
    assert 'no writable numba cache' in r.stderr
    assert r.stdout.split()[1] == '0'                  # compiled, not loaded
    assert not os.listdir(locked)


@needs_jit
def test_warm_up_compiles_what_the_first_solves_use():
    model = RobotModel.builtin('ma1400')
    kernels.warm_up(model)
    dispatchers = [v for v in vars(kernels).values() if hasattr(v, 'signatures')]
    before = {d.__name__: len(d.signatures) for d in dispatchers}
    rng = np.random.default_rng(3)
    q = random_q_within_limits(model, rng, 8)
    Ts = model.fk(q)
    frozen = Ts[0].copy()
    frozen.flags.writeable = False
    seeds = np.stack([q + 0.01, q], axis=-1)[..., 0]                   # strided rows
    for T, seed in ((Ts[1], q[1] + 0.01), (np.asfortranarray(Ts[2]), q[2]), (frozen, q[0]),
                    (Ts[3], seeds[3]), (Ts[4].tolist(), (q[4] + 0.02).tolist())):
        assert model.ik(T, seed).success
    model.ik_path(Ts, q[0])
    model.ik_path(np.asfortranarray(Ts), q[0], max_step=0.5)
    after = {d.__name__: len(d.signatures) for d in dispatchers}
    assert after == before


NODE_WARM_UP_PROBE = textwrap.dedent("""
    import sys
    import numpy as np
    from ma1400_ik.kinematics import (enumeration, kernels, planning, RobotModel,
                                      stretch_on_axis)
    from ma1400_ik.node import NODE_CALLS
    model = RobotModel.builtin('ma1400')
    with kernels.blas_probe_skipped():
        kernels.warm_up(model, calls=NODE_CALLS, layouts=False)
    hidden = 'scipy.linalg' in sys.modules
    dispatchers = [v for m in (kernels, enumeration, stretch_on_axis, planning)
                   for v in vars(m).values() if hasattr(v, 'signatures')]
    before = sum(len(d.signatures) for d in dispatchers)
    rng = np.random.default_rng(11)
    q = rng.uniform(-1.5, 1.5, size=(12, 6))
    Ts = model.fk(q)
    for T, seed in zip(Ts, q):        # what the node calls, with arrays made as it makes them
        model.ik(np.array(T), seed + 0.01)
        model.ik(np.array(T))
        model.ik_all(np.array(T), seed + 0.01)
    model.plan_path(np.array(Ts[:4]), q[0], max_step=0.5)
    after = sum(len(d.signatures) for d in dispatchers)
    print(before, after, hidden)
""")


@needs_jit
def test_the_node_warm_up_loads_what_the_node_calls():
    # A fresh process, as the node's: after the node's warm-up, its calls load nothing more,
    # and numba's BLAS probe did not import scipy.linalg.
    env = dict(os.environ)
    env['PYTHONPATH'] = os.pathsep.join([PACKAGE_ROOT] + env.get('PYTHONPATH', '').split(
        os.pathsep))
    r = subprocess.run([sys.executable, '-c', NODE_WARM_UP_PROBE], env=env,
                       capture_output=True, text=True, timeout=900, cwd='/')
    assert r.returncode == 0, r.stderr
    before, after, hidden = r.stdout.split()
    assert int(before) > 0 and int(after) == int(before)
    assert hidden == 'False'


def test_warm_up_names_an_unknown_call():
    with pytest.raises(ValueError, match=r"unknown calls \['solve'\]"):
        kernels.warm_up(RobotModel.builtin('wu2015'), calls=('ik', 'solve'))


def test_the_blas_probe_block_hides_scipy_linalg_and_restores_the_modules(monkeypatch):
    # As in the node's process, where nothing has imported scipy.linalg yet.
    monkeypatch.delitem(sys.modules, 'scipy.linalg', raising=False)
    with kernels.blas_probe_skipped():
        assert sys.modules['scipy.linalg'] is None
        with pytest.raises(ImportError):
            import scipy.linalg  # noqa: F401
        with kernels.blas_probe_skipped():            # nested: the outer block restores
            assert sys.modules['scipy.linalg'] is None
        assert sys.modules['scipy.linalg'] is None
    assert 'scipy.linalg' not in sys.modules
    with pytest.raises(RuntimeError):
        with kernels.blas_probe_skipped():
            raise RuntimeError('inside')
    assert 'scipy.linalg' not in sys.modules
    # Where it is imported already, the block leaves it alone.
    sentinel = object()
    monkeypatch.setitem(sys.modules, 'scipy.linalg', sentinel)
    with kernels.blas_probe_skipped():
        assert sys.modules['scipy.linalg'] is sentinel
    assert sys.modules['scipy.linalg'] is sentinel
