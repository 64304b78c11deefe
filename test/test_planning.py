"""
Whole-seam planning (``RobotModel.plan_path``): against the greedy chain and brute force.

Every seam is built from FK of joint vectors, so the tests hold for any geometry the model
builders return.
"""

import itertools
import math

from conftest import FK_TOL, wrap
from ma1400_ik.kinematics import RobotModel
from ma1400_ik.kinematics.planning import solve_layers
from ma1400_ik.kinematics.transforms import pose_errors
import numpy as np
import pytest

#: Costs of two plans are the same within this (rad or rad^2): sums of a few hundred steps.
COST_TOL = 1e-9
#: Two plans reach the same configurations within this (rad): ik_path and ik_all each
#: verify to 1e-10 in pose, so their joint values agree to about that.
Q_SAME = 1e-8


def paper_model():
    """Build the paper's arm."""
    return RobotModel.wu2015()


BUILDERS = {'paper': paper_model, 'ma1400': RobotModel.ma1400}


@pytest.fixture(params=sorted(BUILDERS), scope='module')
def any_model(request):
    return BUILDERS[request.param]()


def start_near_t_limit(model):
    """Make a configuration inside the limits with T 10 deg below its upper limit."""
    q0 = np.array([0.1, 0.5, -0.2, 0.2, 1.0, model.qlim[5, 1] - math.radians(10.0)])
    assert model.within_limits(q0)
    return q0


def torch_rotation(model, q0, degrees, n):
    """Poses of ``q0`` with T turned by 0..``degrees``: the torch turning about its own axis."""
    Q = np.repeat(q0[None], n, axis=0)
    Q[:, 5] += np.radians(np.linspace(0.0, degrees, n))
    return model.fk(Q)


def check_plan(model, Ts, plan, max_step):
    """Check what every plan promises: FK-verified q, windings and branches that fit it."""
    ok = plan.ok
    assert plan.q.shape == (len(Ts), 6) and np.all(np.isnan(plan.q[~ok]))
    if ok.any():
        pe, oe = pose_errors(model.fk(plan.q[ok]), Ts[ok])
        assert pe.max() <= FK_TOL and oe.max() <= FK_TOL
        assert np.all(model.within_limits(plan.q[ok]))
        np.testing.assert_allclose(wrap(plan.q[ok]) + 2.0 * np.pi * plan.winding[ok],
                                   plan.q[ok], atol=1e-12)
    for i in np.flatnonzero(ok):
        assert plan.branch[i] == model.branch_of(plan.q[i])
    for start, stop in plan.segments():
        if max_step is not None and stop - start > 1:
            assert np.max(np.abs(np.diff(plan.q[start:stop], axis=0))) <= max_step


def path_cost(Q, cost='max_abs', weights=np.ones(6)):
    d = np.diff(Q, axis=0)
    if cost == 'max_abs':
        return float(np.sum(np.max(np.abs(d) * weights, axis=1)))
    return float(np.sum(d * d * weights))


# ------------------------------------------------------------------ greedy chain vs plan


def test_torch_rotation_from_the_t_limit_fails_greedy_and_plans_whole(any_model):
    model = any_model
    q0 = start_near_t_limit(model)
    Ts = torch_rotation(model, q0, 300.0, 301)
    max_step = 0.1
    Q, ok = model.ik_path(Ts, q0, max_step=max_step)
    assert not ok.all(), 'the greedy chain should run into the T limit'
    plan = model.plan_path(Ts, max_step=max_step)
    assert plan.success and plan.ok.all() and plan.breaks.size == 0, plan.message
    check_plan(model, Ts, plan, max_step)
    assert plan.continuous_prefix() == len(Ts)
    # 300 deg of T in 1 deg steps: no plan can be cheaper than 300 deg of largest move.
    assert plan.cost >= math.radians(300.0) - COST_TOL


def test_seeded_plan_must_start_within_max_step_of_the_seed(any_model):
    model = any_model
    q0 = start_near_t_limit(model)
    Ts = torch_rotation(model, q0, 300.0, 301)
    plan = model.plan_path(Ts, seed=q0, max_step=0.1)
    assert plan.status == 'no_continuous' and plan.breaks.size == 1, plan.message
    check_plan(model, Ts, plan, 0.1)
    first = plan.segments()[0]
    if plan.breaks[0] > 0:       # the arm starts from the seed, then must reconfigure
        assert first[0] == 0
        assert np.max(np.abs(plan.q[0] - q0)) <= 0.1
    assert plan.continuous_prefix() == plan.breaks[0]


# ------------------------------------------------------------------ minimal breaks


def minimal_breaks(layers, max_step):
    """
    Count the fewest breaks independently: grow each segment as far as any path reaches.

    A stretch that one continuous path covers stays coverable when shortened, so extending
    every segment as far as possible needs the fewest segments.
    """
    breaks = []
    reach = np.ones(layers[0].shape[0], dtype=bool)
    for i in range(1, len(layers)):
        P, Q = layers[i - 1][reach], layers[i]
        step = np.max(np.abs(Q[None] - P[:, None]), axis=2)
        reach = np.any(step <= max_step, axis=0)
        if not reach.any():
            breaks.append(i)
            reach = np.ones(Q.shape[0], dtype=bool)
    return breaks


def test_two_full_turns_of_the_torch_get_the_fewest_breaks(any_model):
    model = any_model
    q0 = start_near_t_limit(model)
    Ts = torch_rotation(model, q0, 720.0, 241)
    plan = model.plan_path(Ts, max_step=0.1)
    layers = [model.ik_all(T) for T in Ts]
    want = minimal_breaks(layers, 0.1)
    assert len(want) >= 1       # 720 deg cannot fit the T range in one segment
    assert plan.status == 'no_continuous' and plan.ok.all()
    assert plan.breaks.size == len(want), (plan.breaks, want)
    check_plan(model, Ts, plan, 0.1)


def test_jumps_in_the_seam_are_exactly_the_breaks(any_model):
    model = any_model
    q0 = np.array([-0.6, 0.4, -0.1, 0.3, 0.9, -0.5])
    Q = np.repeat(q0[None], 30, axis=0)
    Q[:, 0] += 0.01 * np.arange(30)
    Q[10:, 0] += 0.5              # the seam itself jumps twice
    Q[20:, 0] += 0.5
    Ts = model.fk(Q)
    plan = model.plan_path(Ts, max_step=0.1)
    layers = [model.ik_all(T) for T in Ts]
    assert plan.breaks.tolist() == [10, 20] == minimal_breaks(layers, 0.1)
    assert plan.segments() == [(0, 10), (10, 20), (20, 30)]
    check_plan(model, Ts, plan, 0.1)


def test_an_unreachable_waypoint_is_a_gap_and_the_next_one_a_break(any_model):
    model = any_model
    q0 = np.array([-0.6, 0.4, -0.1, 0.3, 0.9, -0.5])
    Q = np.repeat(q0[None], 12, axis=0)
    Q[:, 1] += 0.01 * np.arange(12)
    Ts = model.fk(Q)
    Ts[5, :3, 3] += 10.0          # 10 m away: out of reach
    plan = model.plan_path(Ts, seed=q0, max_step=0.1)
    assert plan.status == 'unreachable' and '5' in plan.message
    assert plan.ok.tolist() == [True] * 5 + [False] + [True] * 6
    assert plan.breaks.tolist() == [6] and plan.segments() == [(0, 5), (6, 12)]
    assert plan.continuous_prefix() == 5
    check_plan(model, Ts, plan, 0.1)


# ------------------------------------------------------------------ optimality


def edge_costs(A, B, max_step, cost, weights):
    """
    Cost and validity of every edge between two layers, in numpy (the planner's are loops).

    :param A: ndarray (ka, 6), rad. :param B: ndarray (kb, 6), rad.
    :return: (cost (ka, kb), valid bool (ka, kb)).
    """
    d = B[None, :, :] - A[:, None, :]
    c = np.max(np.abs(d) * weights, axis=2) if cost == 'max_abs' \
        else np.sum(d * d * weights, axis=2)
    return c, np.max(np.abs(d), axis=2) <= max_step


def brute_force(layers, seed, max_step, cost, weights):
    """Find the best (breaks, cost) by enumerating every choice of one node per layer."""
    combos = np.array(list(itertools.product(*[range(L.shape[0]) for L in layers])))
    breaks = np.zeros(len(combos))
    total = np.zeros(len(combos))
    if seed is not None:
        c, valid = edge_costs(seed[None], layers[0], max_step, cost, weights)
        breaks += ~valid[0, combos[:, 0]]
        total += c[0, combos[:, 0]]
    for i in range(1, len(layers)):
        c, valid = edge_costs(layers[i - 1], layers[i], max_step, cost, weights)
        breaks += ~valid[combos[:, i - 1], combos[:, i]]
        total += c[combos[:, i - 1], combos[:, i]]
    fewest = breaks.min()
    return int(fewest), float(total[breaks == fewest].min())


@pytest.mark.parametrize('cost', ['max_abs', 'sum_sq'])
def test_optimal_against_brute_force_on_small_random_seams(cost):
    model = paper_model()
    rng = np.random.default_rng(13)
    lo, hi = model.qlim[:, 0], model.qlim[:, 1]
    checked = 0
    while checked < 60:
        q0 = lo + 0.1 + (hi - lo - 0.2) * rng.uniform(size=6)
        n = int(rng.integers(2, 6))
        Q = q0 + np.cumsum(rng.normal(scale=0.05, size=(n, 6)), axis=0)
        Ts = model.fk(Q)
        layers = [model.ik_all(T) for T in Ts]
        if any(L.shape[0] == 0 for L in layers) or np.prod([len(L) for L in layers]) > 50000:
            continue
        seed = q0 + rng.normal(scale=0.05, size=6) if rng.uniform() < 0.5 else None
        max_step = float(rng.choice([0.04, 0.08, 0.12, 0.5, 4.0]))
        weights = rng.uniform(0.2, 2.0, size=6)
        plan = model.plan_path(Ts, seed=seed, max_step=max_step, cost=cost, weights=weights)
        want_breaks, want_cost = brute_force(layers, seed, max_step, cost, weights)
        assert plan.breaks.size == want_breaks
        assert abs(plan.cost - want_cost) <= COST_TOL * max(1.0, want_cost)
        check_plan(model, Ts, plan, max_step)
        checked += 1


@pytest.mark.parametrize('cost', ['max_abs', 'sum_sq'])
def test_the_dynamic_programme_is_optimal_on_random_node_clouds(cost):
    # Nodes packed close together so that consecutive layers are only partly connected:
    # every kind of choice between continuing and breaking comes up.
    rng = np.random.default_rng(7)
    for _ in range(300):
        n = int(rng.integers(1, 7))
        layers = [rng.uniform(-0.3, 0.3, size=(int(rng.integers(1, 5)), 6)) for _ in range(n)]
        seed = rng.uniform(-0.3, 0.3, size=6) if rng.uniform() < 0.5 else None
        weights = rng.uniform(0.2, 2.0, size=6)
        choice, breaks, total = solve_layers(layers, seed, 0.25, cost, weights)
        want_breaks, want_cost = brute_force(layers, seed, 0.25, cost, weights)
        assert len(breaks) == want_breaks and abs(total - want_cost) <= COST_TOL
        Q = np.array([L[c] for L, c in zip(layers, choice)])
        if seed is not None:
            Q = np.vstack([seed, Q])
            breaks = [b + 1 for b in breaks]
        d = edge_costs(Q[:-1], Q[1:], 0.25, cost, weights)
        steps = np.arange(1, len(Q))
        valid = d[1][steps - 1, steps - 1]
        assert sorted(np.flatnonzero(~valid) + 1) == breaks     # breaks are real gaps
        assert abs(np.sum(d[0][steps - 1, steps - 1]) - total) <= COST_TOL


def test_the_plan_cost_is_the_cost_of_its_own_moves(any_model):
    model = any_model
    q0 = start_near_t_limit(model)
    Ts = torch_rotation(model, q0, 720.0, 121)
    Ts[50, :3, 3] += 10.0         # a gap: the move across it counts as well
    plan = model.plan_path(Ts, seed=q0, max_step=0.2)
    assert plan.breaks.size >= 2
    assert abs(path_cost(np.vstack([q0, plan.q[plan.ok]])) - plan.cost) <= COST_TOL


def test_a_reconfiguration_stays_on_the_branch_and_unwinds_t(any_model):
    model = any_model
    q0 = start_near_t_limit(model)
    Ts = torch_rotation(model, q0, 300.0, 301)
    plan = model.plan_path(Ts, seed=q0, max_step=0.1, cost='sum_sq')
    b = int(plan.breaks[0])
    jump = plan.q[b] - plan.q[b - 1] if b else plan.q[0] - q0
    # The cheapest reconfiguration turns T back by one winding and moves nothing else much.
    assert abs(abs(jump[5]) - 2.0 * np.pi) < 0.1 and np.max(np.abs(jump[:5])) < 0.1


# ------------------------------------------------------------------ agreement with ik_path


def weld_seam(model, q0, n):
    """Make a 0.2 m line and a quarter circle at fixed orientation, from FK of ``q0``."""
    T0 = model.fk(q0)
    Ts = np.repeat(T0[None], n, axis=0)
    m = n // 2
    Ts[:m, :3, 3] += np.outer(np.linspace(0.0, 0.2, m), [0.0, 1.0, 0.0])
    angle = np.linspace(0.0, 0.5 * np.pi, n - m + 1)[1:]
    centre = Ts[m - 1, :3, 3] + np.array([0.1, 0.0, 0.0])
    Ts[m:, :3, 3] = centre + 0.1 * np.stack([-np.cos(angle), np.sin(angle),
                                             np.zeros_like(angle)], axis=-1)
    return Ts


@pytest.mark.parametrize('cost', ['max_abs', 'sum_sq'])
def test_plan_equals_ik_path_where_the_chain_is_complete_and_optimal(any_model, cost):
    model = any_model
    q0 = np.array([0.0, 0.35, -0.25, 0.0, 1.2, 0.0])
    Ts = weld_seam(model, q0, 200)
    Qg, okg = model.ik_path(Ts, q0, max_step=0.1)
    assert okg.all()
    plan = model.plan_path(Ts, seed=q0, max_step=0.1, cost=cost)
    assert plan.success, plan.message
    chain_cost = path_cost(np.vstack([q0, Qg]), cost)
    assert plan.cost <= chain_cost + COST_TOL     # the plan is never worse than the chain
    np.testing.assert_allclose(plan.q, Qg, atol=Q_SAME)
    check_plan(model, Ts, plan, 0.1)


def test_without_max_step_nothing_breaks_and_the_cost_is_no_worse(any_model):
    model = any_model
    q0 = start_near_t_limit(model)
    Ts = torch_rotation(model, q0, 720.0, 61)
    plan = model.plan_path(Ts, seed=q0)
    Qg, okg = model.ik_path(Ts, q0)
    assert plan.success and plan.breaks.size == 0
    assert plan.cost <= path_cost(np.vstack([q0, Qg])) + COST_TOL


# ------------------------------------------------------------------ bad input


@pytest.mark.parametrize('kwargs, words', [
    ({'Ts': np.zeros((3, 3, 3))}, 'Ts'),
    ({'cost': 'l1'}, 'cost'),
    ({'weights': [1.0, 2.0]}, 'weights'),
    ({'weights': [1.0, 1.0, 1.0, 1.0, 1.0, -1.0]}, 'weights'),
    ({'max_step': 0.0}, 'max_step'),
    ({'seed': [0.0, 0.0]}, 'seed'),
])
def test_programmer_errors_raise_value_error_naming_the_argument(model, kwargs, words):
    args = {'Ts': model.fk(np.zeros((2, 6)))}
    args.update(kwargs)
    with pytest.raises(ValueError, match=words):
        model.plan_path(**args)


def test_a_nan_seed_plans_nothing(model):
    plan = model.plan_path(model.fk(np.zeros((3, 6))), seed=[np.nan] * 6)
    assert plan.status == 'invalid_seed' and not plan.ok.any()


def test_a_non_rigid_pose_is_reported_and_the_rest_planned(model):
    Ts = model.fk(np.array([[0.0, 0.3, -0.2, 0.0, 1.0, 0.01 * k] for k in range(5)]))
    Ts[2, :3, :3] *= 2.0
    plan = model.plan_path(Ts, max_step=0.1)
    assert plan.status == 'invalid_pose'
    assert plan.ok.tolist() == [True, True, False, True, True]
    assert plan.breaks.tolist() == [3]


def test_an_empty_seam_is_an_empty_success(model):
    plan = model.plan_path(np.zeros((0, 4, 4)))
    assert plan.success and plan.q.shape == (0, 6) and plan.segments() == []


def test_the_compiled_programme_agrees_with_its_python_source():
    from ma1400_ik.kinematics.kernels import JIT, py_func
    from ma1400_ik.kinematics.planning import _dynamic_programme
    if not JIT:
        pytest.skip('kernels not compiled (MA1400_IK_NO_JIT=1)')
    rng = np.random.default_rng(11)
    for trial in range(40):
        counts = rng.integers(0, 5, size=int(rng.integers(1, 9))).astype(np.int64)
        offsets = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
        Q = rng.uniform(-0.3, 0.3, size=(int(offsets[-1]), 6))
        seed, has_seed = rng.uniform(-0.3, 0.3, size=6), bool(trial % 2)
        w = rng.uniform(0.2, 2.0, size=6)
        out = []
        for fn in (_dynamic_programme, py_func(_dynamic_programme)):
            choice = np.full(len(counts), -1, dtype=np.int64)
            is_break = np.zeros(len(counts), dtype=np.bool_)
            total = fn(Q, offsets, seed, has_seed, 0.25, trial % 4 // 2, w, choice, is_break)
            out.append((choice.tolist(), is_break.tolist(), total))
        assert out[0][:2] == out[1][:2] and abs(out[0][2] - out[1][2]) <= 1e-12
