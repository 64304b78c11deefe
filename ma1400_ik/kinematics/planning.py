"""
Whole-seam planning: one joint path through every IK solution of every pose of a seam.

The seam's N poses make a layered graph. The nodes of waypoint i are every solution of pose i
within the joint limits, every 2 pi winding included (``RobotModel.ik_all_many``). An edge joins a
node of waypoint i - 1 to a node of waypoint i when no joint moves further than ``max_step``
(rad). Dynamic programming over the layers finds, exactly, the path with the fewest breaks
and, among those, the lowest cost: O(N k^2) for k nodes per waypoint, in one compiled
kernel (``kernels._kernel``: numba, or plain Python with ``MA1400_IK_NO_JIT=1``).

Breaks. The plan is a sequence of segments; inside a segment every step is an edge. A break
at waypoint i means the arm leaves the seam between waypoints i - 1 and i and must be brought
to ``q[i]`` by a separate move (a reconfiguration: lift off, turn a wrist joint back by a
winding, change branch...). Nothing is interpolated across it:

- ``q[i - 1]`` is the last configuration of the segment before the break and ``q[i]`` the
  first configuration of the segment after it; both are FK-verified solutions of their poses.
- A waypoint without a solution within the limits has ``ok`` False and ``q`` NaN; the next
  solved waypoint starts a new segment and is a break (the seam is interrupted there).
  Without a seed, unsolved waypoints before the first solved one are not a break.
- With a seed, waypoint 0 is a break when no solution of pose 0 is within ``max_step`` of
  the seed (the arm cannot start the seam from where it is).

Cost. The sum over every move between consecutive solved waypoints (with a seed, from the
seed to the first one too) of the move's cost: the largest weighted joint move
``max_j w_j |dq_j|`` (``'max_abs'``, rad) or the weighted sum of squares ``sum_j w_j dq_j^2``
(``'sum_sq'``, rad^2). The moves at breaks count as the straight joint move from ``q[i - 1]``
to ``q[i]``, so among plans with as few breaks the reconfigurations are kept small too (the
real reconfiguration motion is not planned here).
"""

from dataclasses import dataclass
import math
from typing import List, Optional

import numpy as np

from .kernels import _kernel
from .transforms import pose_errors, rigid_mask

TWO_PI = 2.0 * math.pi
#: Edge costs ``plan_path`` knows.
COSTS = ('max_abs', 'sum_sq')
_COST_CODE = {'max_abs': 0, 'sum_sq': 1}
#: Every value ``PathPlan.status`` can take.
PLAN_STATUSES = ('success', 'no_continuous', 'joint_limits', 'unreachable', 'invalid_pose',
                 'invalid_seed')


@dataclass
class PathPlan:
    """
    Outcome of one whole-seam plan (see the module docstring for breaks and cost).

    :ivar q: ndarray, shape (N, 6), joint values (rad); NaN where ``ok`` is False.
    :ivar ok: bool ndarray, shape (N,): waypoint solved (``q`` FK-verified to the model's
        tolerance).
    :ivar status: one of :data:`PLAN_STATUSES`; 'success' means every waypoint solved in one
        continuous segment (from the seed, when one was given).
    :ivar message: a sentence a user can act on.
    :ivar cost: float, the plan's cost (rad for 'max_abs', rad^2 for 'sum_sq').
    :ivar branch: list of N dicts (shoulder, elbow, wrist, as ``RobotModel.branch_of``), None
        where not ``ok``.
    :ivar winding: int ndarray, shape (N, 6): the 2 pi winding of each joint,
        ``round((q - wrap(q)) / 2 pi)`` with ``wrap`` to (-pi, pi]; 0 where not ``ok``.
    :ivar breaks: int ndarray, ascending waypoint indices where a new segment starts.
    :ivar n_solutions: int ndarray, shape (N,): nodes of each waypoint (solutions within the
        limits, windings included).
    """

    q: np.ndarray
    ok: np.ndarray
    status: str
    message: str
    cost: float
    branch: List[Optional[dict]]
    winding: np.ndarray
    breaks: np.ndarray
    n_solutions: np.ndarray

    def __post_init__(self):
        if self.status not in PLAN_STATUSES:
            raise ValueError('unknown plan status %r' % (self.status,))

    @property
    def success(self):
        """Tell whether every waypoint is solved in one continuous segment."""
        return self.status == 'success'

    def segments(self):
        """
        List the continuous segments of the plan.

        :return: list of (start, stop) waypoint index pairs, ``stop`` exclusive; every
            waypoint of a segment is ``ok``.
        """
        out = []
        starts = set(self.breaks.tolist())
        start = None
        for i, good in enumerate(self.ok.tolist()):
            if start is not None and (not good or i in starts):
                out.append((start, i))
                start = None
            if good and start is None:
                start = i
        if start is not None:
            out.append((start, len(self.ok)))
        return out

    def continuous_prefix(self):
        """Count the waypoints from 0 on that the arm follows without a break or a gap."""
        segs = self.segments()
        if not segs or segs[0][0] != 0 or (self.breaks.size and self.breaks[0] == 0):
            return 0
        return segs[0][1]

    def largest_step(self):
        """Largest single-joint move (rad) between consecutive waypoints of one segment."""
        best = 0.0
        for start, stop in self.segments():
            if stop - start > 1:
                best = max(best, float(np.max(np.abs(np.diff(self.q[start:stop], axis=0)))))
        return best


def plan_path(model, Ts, seed=None, max_step=None, cost='max_abs', weights=None):
    """
    Plan a whole seam over every solution of every pose (see the module docstring).

    :param model: RobotModel.
    :param Ts: array-like, shape (N, 4, 4), tool poses in the base frame (m).
    :param seed: array-like, shape (6,), rad: where the arm is before waypoint 0; None for a
        free start.
    :param max_step: float (rad) or None (no limit): the largest joint move of an edge.
    :param cost: 'max_abs' or 'sum_sq'.
    :param weights: array-like, shape (6,), >= 0, per-joint weights of the cost (default ones).
    :return: PathPlan.
    :raises ValueError: for a wrong shape, cost, weights or max_step (programmer errors).
    """
    Ts = np.asarray(Ts, dtype=float)
    if Ts.ndim != 3 or Ts.shape[1:] != (4, 4):
        raise ValueError('Ts must have shape (N, 4, 4), got %s' % (Ts.shape,))
    if cost not in COSTS:
        raise ValueError('cost must be one of %s, got %r' % (', '.join(COSTS), cost))
    w = np.ones(6) if weights is None else np.asarray(weights, dtype=float)
    if w.shape != (6,) or not np.all(np.isfinite(w)) or np.any(w < 0.0):
        raise ValueError('weights must be 6 finite numbers >= 0, got %r' % (weights,))
    if max_step is not None and not max_step > 0.0:
        raise ValueError('max_step must be a positive number of radians, got %r' % (max_step,))
    seed_q = None
    if seed is not None:
        seed_q = np.asarray(seed, dtype=float)
        if seed_q.shape != (6,):
            raise ValueError('seed must have shape (6,), got %s' % (seed_q.shape,))
    n = Ts.shape[0]
    if seed_q is not None and not np.all(np.isfinite(seed_q)):
        return _empty_plan(n, 'invalid_seed', 'The seed must be finite (rad), got %s.'
                           % seed_q.tolist())
    rigid = rigid_mask(Ts) if n else np.zeros(0, dtype=bool)
    # Every waypoint's solutions in one batch call (a pose that is not rigid has none).
    Q, counts = model.ik_all_many(Ts)
    choice, breaks, total = _solve(Q, counts, seed_q, max_step, cost, w)
    return _make_plan(model, Ts, Q, counts, rigid, choice, breaks, total, seed_q)


def solve_layers(layers, seed, max_step, cost, weights):
    """
    Dynamic programming over the layers: fewest breaks, then lowest cost.

    :param layers: list of N ndarrays (k_i, 6), rad (k_i may be 0).
    :param seed: ndarray (6,) or None.
    :param max_step: float (rad) or None. :param cost: one of :data:`COSTS`.
    :param weights: ndarray (6,), >= 0.
    :return: (choice, breaks, cost): int ndarray (N,) of the chosen node per layer (-1 where
        the layer is empty), sorted list of break indices, float total cost.
    """
    counts = np.array([L.shape[0] for L in layers], dtype=np.int64)
    Q = np.concatenate([np.asarray(L, dtype=float).reshape(-1, 6) for L in layers]) \
        if layers else np.zeros((0, 6))
    return _solve(Q, counts, seed, max_step, cost, np.asarray(weights, dtype=float))


def _solve(Q, counts, seed, max_step, cost, weights):
    """:func:`solve_layers` on the layers' rows stacked, ``Q`` (M, 6), ``counts`` (N,)."""
    n = counts.shape[0]
    offsets = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(counts, out=offsets[1:])
    choice = np.full(n, -1, dtype=np.int64)
    is_break = np.zeros(n, dtype=np.bool_)
    total = _dynamic_programme(
        np.ascontiguousarray(Q, dtype=float), offsets,
        np.zeros(6) if seed is None else np.ascontiguousarray(seed, dtype=float),
        seed is not None, math.inf if max_step is None else float(max_step),
        _COST_CODE[cost], np.ascontiguousarray(weights, dtype=float), choice, is_break)
    return choice, np.flatnonzero(is_break).tolist(), total


@_kernel
def _dynamic_programme(Q, offsets, seed, has_seed, max_step, cost, w, choice, is_break):
    """
    Run the dynamic programme of :func:`solve_layers`, layer by layer over the stacked rows.

    Per node b of layer i: B[b] the fewest breaks and C[b] the lowest cost of a path from the
    start to it; parent[b] the node of the previous solved layer it comes from (its index in
    that layer; -1 for a free start) and jumped[b] whether that move is a break. A node is
    reached either along an edge from the previous layer (when that layer is waypoint i - 1:
    among the valid edges, fewest breaks first, then cost) or by a break from any node with
    the fewest breaks so far (then cost); the break wins when it has fewer breaks, or as many
    and a strictly lower cost. Ties keep the lowest index (as numpy's argmin).

    :param Q: ndarray (M, 6), rad: layer i's nodes are rows offsets[i]:offsets[i + 1].
    :param offsets: int64 ndarray (N + 1,). :param seed: ndarray (6,), used if ``has_seed``.
    :param max_step: float, rad (inf: no limit). :param cost: 0 'max_abs', 1 'sum_sq'.
    :param w: ndarray (6,), the weights. :param choice: int64 ndarray (N,), filled with the
        chosen node per layer (-1 where empty). :param is_break: bool ndarray (N,), filled.
    :return: the total cost (0.0 when no layer is solved).
    """
    n = offsets.shape[0] - 1
    m = Q.shape[0]
    B, C = np.empty(m), np.empty(m)
    parent = np.empty(m, dtype=np.int64)
    jumped = np.zeros(m, dtype=np.bool_)
    source = np.full(n, -1, dtype=np.int64)
    # The previous solved layer: -2 none yet (a free start), -1 the seed (one node, B = C = 0).
    last = -1 if has_seed else -2
    for i in range(n):
        o0, o1 = offsets[i], offsets[i + 1]
        if o1 == o0:
            continue
        if last == -2:
            for b in range(o0, o1):
                B[b], C[b], parent[b], jumped[b] = 0.0, 0.0, -1, False
            last = i
            continue
        p0, p1 = (0, 1) if last == -1 else (offsets[last], offsets[last + 1])
        fewest = math.inf
        for a in range(p0, p1):
            fewest = min(fewest, 0.0 if last == -1 else B[a])
        continuing = last == i - 1
        for b in range(o0, o1):
            b_cost, b_arg = math.inf, -1                  # the best break
            e_breaks, e_cost, e_arg = math.inf, math.inf, -1      # the best edge
            for a in range(p0, p1):
                c, step = 0.0, 0.0
                for j in range(6):
                    d = Q[b, j] - (seed[j] if last == -1 else Q[a, j])
                    step = max(step, abs(d))
                    if cost == 0:
                        c = max(c, abs(d) * w[j])
                    else:
                        c += d * d * w[j]
                pb = 0.0 if last == -1 else B[a]
                v = (0.0 if last == -1 else C[a]) + c
                if pb == fewest and v < b_cost:
                    b_cost, b_arg = v, a - p0
                if continuing and step <= max_step:
                    if pb < e_breaks:
                        e_breaks, e_cost, e_arg = pb, v, a - p0
                    elif pb == e_breaks and v < e_cost:
                        e_cost, e_arg = v, a - p0
            b_breaks = fewest + 1.0
            if not continuing or e_breaks > b_breaks or (e_breaks == b_breaks
                                                         and b_cost < e_cost):
                B[b], C[b], parent[b], jumped[b] = b_breaks, b_cost, b_arg, True
            else:
                B[b], C[b], parent[b], jumped[b] = e_breaks, e_cost, e_arg, False
        source[i] = last
        last = i
    if last < 0:
        return 0.0
    # The end: fewest breaks, then lowest cost; then back along the parents.
    i, best = last, offsets[last]
    for b in range(offsets[last], offsets[last + 1]):
        if B[b] < B[best] or (B[b] == B[best] and C[b] < C[best]):
            best = b
    total = C[best]
    b = best - offsets[i]
    while i >= 0:
        choice[i] = b
        row = offsets[i] + b
        if jumped[row]:
            is_break[i] = True
        if parent[row] < 0:
            break
        i, b = source[i], parent[row]
    return total


def _empty_plan(n, status, message):
    return PathPlan(np.full((n, 6), np.nan), np.zeros(n, dtype=bool), status, message, 0.0,
                    [None] * n, np.zeros((n, 6), dtype=int), np.zeros(0, dtype=int),
                    np.zeros(n, dtype=int))


def _make_plan(model, Ts, Q, counts, rigid, choice, breaks, total, seed):
    n = Ts.shape[0]
    q = np.full((n, 6), np.nan)
    ok = choice >= 0
    starts = np.cumsum(counts) - counts
    q[ok] = Q[starts[ok] + choice[ok]]
    if ok.any():
        # ik_all verifies every row already; this states the guarantee at the plan's edge.
        pe, oe = pose_errors(model.fk(q[ok]), Ts[ok])
        if not (np.all(pe <= model.tolerance) and np.all(oe <= model.tolerance)):
            raise RuntimeError('a planned configuration failed its FK check (pos %.3g m, '
                               'rot %.3g rad)' % (pe.max(), oe.max()))
    winding = np.zeros((n, 6), dtype=int)
    winding[ok] = np.round((q[ok] - _wrap(q[ok])) / TWO_PI).astype(int)
    branch = [model.branch_of(q[i]) if ok[i] else None for i in range(n)]
    status, message = _summary(model, Ts, rigid, ok, breaks, seed, n)
    return PathPlan(q, ok, status, message, total, branch, winding,
                    np.array(breaks, dtype=int), counts.astype(int))


def _summary(model, Ts, rigid, ok, breaks, seed, n):
    status, message = _status(model, Ts, rigid, ok, breaks, seed, n)
    if status not in ('success', 'no_continuous') and ok.any():
        first = int(np.flatnonzero(ok)[0])
        message += ' The plan has %d segment(s), %d break(s).' % (
            len(breaks) + (0 if first in breaks else 1), len(breaks))
    return status, message


def _status(model, Ts, rigid, ok, breaks, seed, n):
    bad = np.flatnonzero(~ok)
    if bad.size:
        invalid = np.flatnonzero(~rigid)
        if invalid.size:
            return 'invalid_pose', ('%d waypoint(s) are not rigid poses (first: %d); the rest '
                                    'is planned around them.' % (invalid.size, invalid[0]))
        unreachable = [i for i in bad.tolist()
                       if model.ik_all(Ts[i], within_limits=False).shape[0] == 0]
        if unreachable:
            return 'unreachable', ('%d waypoint(s) are out of reach (first: %d), %d more have '
                                   'no solution within the joint limits.'
                                   % (len(unreachable), unreachable[0],
                                      bad.size - len(unreachable)))
        return 'joint_limits', ('%d waypoint(s) have solutions, none within the joint limits '
                                '(first: %d).' % (bad.size, bad[0]))
    if breaks:
        shown = ', '.join(str(b) for b in breaks[:10]) + (', ...' if len(breaks) > 10 else '')
        where = 'from the seed to waypoint 0' if breaks[0] == 0 and seed is not None else ''
        return 'no_continuous', ('No continuous path covers the seam: %d break(s), at waypoint'
                                 '(s) %s%s; the arm must reconfigure there.'
                                 % (len(breaks), shown, ' (%s)' % where if where else ''))
    return 'success', 'Planned all %d waypoint(s) in one continuous segment.' % n


def _wrap(x):
    """Angles wrapped to (-pi, pi]."""
    return np.pi - np.mod(np.pi - x, TWO_PI)
