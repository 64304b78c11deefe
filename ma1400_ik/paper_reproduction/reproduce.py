"""
The paper's experiments, recomputed with our code: its cases, sweeps and claims.

Used by the command line (``ma1400-ik plot-error``, ``sweep``, ``report``), by the figures in
``docs/figures/`` and by the test that keeps ``docs/reproduction.md`` true. Angles at this
edge are in degrees (as in the paper), marked ``_deg``.
"""

import math

import numpy as np

from ..kinematics import branch, paper

#: The paper's ten cases (theta1..theta6, deg). OCR lost some signs; these are the readings
#: used here (both readings of the ambiguous ones are tested in test_kinematics_paper.py).
CASES_DEG = {
    1: (45.1, 23.6, 12.7, 56.7, 34.2, 78.9),      # arm and wrist down
    2: (-67.8, 78.3, -95.6, 47.8, 27.8, 123.4),   # arm and wrist up
    3: (45.1, 23.6, 12.7, 56.7, -27.8, 78.9),     # arm down, wrist up
    4: (-67.8, 78.3, -95.6, 47.8, 34.2, 123.4),   # arm up, wrist down
    5: (45.1, 23.6, 12.7, 56.7, 0.2, 78.9),       # as 1-4 with theta5 small
    6: (-67.8, 78.3, -95.6, 47.8, 0.1, 123.4),
    7: (45.1, 23.6, 12.7, 56.7, -0.2, 78.9),
    8: (-67.8, 78.3, -95.6, 47.8, 0.1, 123.4),
    9: (45.1, 23.6, 12.7, 56.7, 0.0, 78.9),       # theta5 = 0
    10: (-67.8, 78.3, -95.6, 47.8, 0.0, 123.4),
}
JOINTS = {'theta1': 0, 'theta4': 3, 'theta5': 4, 'theta6': 5}


def joint_error_deg(q, q_true):
    """Largest wrapped joint difference (deg) between two configurations (rad)."""
    d = (np.asarray(q) - np.asarray(q_true) + math.pi) % (2.0 * math.pi) - math.pi
    return math.degrees(float(np.max(np.abs(d))))


def error_curve(model, case, t6g_deg):
    """
    Figures 2-11: the paper's Error(t6g) and the default method's residual, both in degrees.

    :param t6g_deg: ndarray (M,) of guesses (deg).
    :return: (paper_error_deg, default_residual_deg): ndarrays (M,). The default's residual is
        asin(f_b(t6g)), the angle by which the joint-4 axis misses the plane it must lie in.
    """
    q = np.radians(CASES_DEG[case])
    T = model.fk(q)
    theta = model.q_to_theta(q)
    shoulder, elbow = model.arm_signs(theta)
    wrist = 1.0 if math.sin(theta[4]) >= 0.0 else -1.0
    P = branch.pose_floats(model.flange_pose(T), model.geometry)
    e = np.array([paper.error_deg(model.geometry, P, t, shoulder, elbow, wrist)[0]
                  for t in t6g_deg])
    f = np.array([branch.branch_scalar(model.geometry, P, math.radians(t), shoulder, elbow)
                  for t in t6g_deg])
    return e, np.degrees(np.arcsin(np.clip(f, -1.0, 1.0)))


def sweep(model, joint, case=1, guess='a5zero', values_deg=None, progress=None):
    """
    Figures 12-19: sweep one joint of a case and solve each pose with both methods.

    :param joint: 'theta1', 'theta4', 'theta6' or 'theta5'.
    :param guess: 'a5zero' (the a5 = 0 closed form, the paper's Step 1) or 'near' (the true
        configuration with theta6 + 1 deg).
    :return: dict of ndarrays: values_deg, paper_error_deg (NaN where no guess or no
        convergence), paper_iterations, default_error_deg (the default solution nearest the
        true configuration; the default always enumerates every solution), guess_missing.
    """
    if values_deg is None:
        values_deg = (np.arange(-120.0, 120.01, 0.5) if joint == 'theta5'
                      else np.arange(-179.0, 179.01, 1.0))
    out = {k: np.full(len(values_deg), np.nan) for k in
           ('paper_error_deg', 'paper_iterations', 'default_error_deg')}
    out['guess_missing'] = np.zeros(len(values_deg), dtype=bool)
    for i, v in enumerate(values_deg):
        q_deg = list(CASES_DEG[case])
        q_deg[JOINTS[joint]] = v
        q = np.radians(q_deg)
        T = model.fk(q)
        if guess == 'a5zero':
            g = paper.initial_guess(model, T, q)
        else:
            g = q.copy()
            g[5] += math.radians(1.0)
        if g is None:
            out['guess_missing'][i] = True
        else:
            r = model.ik(T, seed=g, method='paper')
            out['paper_iterations'][i] = r.iterations
            if r.success:
                out['paper_error_deg'][i] = joint_error_deg(r.q, q)
        S = model.ik_all(T, within_limits=False)
        out['default_error_deg'][i] = min(joint_error_deg(s, q) for s in S)
        if progress is not None:
            progress(i + 1, len(values_deg))
    out['values_deg'] = np.asarray(values_deg, dtype=float)
    return out


def branch_roots(model, case, theta5_deg):
    """
    Figure 20: every solution on the case's arm branch at a given theta5.

    :return: sorted theta6 values (deg) of the solutions sharing the case's shoulder and
        elbow (both wrist signs).
    """
    q_deg = list(CASES_DEG[case])
    q_deg[4] = theta5_deg
    q = np.radians(q_deg)
    want = model.branch_of(q)
    S = model.ik_all(model.fk(q), within_limits=False)
    t6 = [math.degrees(s[5]) for s in S
          if model.branch_of(s)['shoulder'] == want['shoulder']
          and model.branch_of(s)['elbow'] == want['elbow']]
    return np.sort(t6)


def curves_claim(model):
    """
    Summarise Figures 2-11 in numbers: slope of Error at its root and its 360-degree jumps.

    :return: one row as :func:`claims` makes them.
    """
    t = np.arange(-180.0, 180.0, 0.05)
    slopes, jumps, smooth = {}, {}, 0.0
    for case in CASES_DEG:
        e, f = error_curve(model, case, t)
        defined = np.isfinite(e)            # Error is undefined where sin(theta5) = 0
        de = np.abs(np.diff(e[defined]))
        tm = t[defined][1:]
        jumps[case] = int(np.sum(de > 300.0))                    # the 360-degree wraps
        near = de[(np.abs(tm - CASES_DEG[case][5]) <= 1.0) & (de < 300.0)]
        slopes[case] = float(np.max(near))
        smooth = max(smooth, float(np.max(np.abs(np.diff(f)))))
    return ('Error(t6g) curves of cases 1-10 (Figures 2-11)',
            'nearly straight for theta5 far from 0; a steep drop near the root for theta5 '
            'small, vertical at theta5 = 0; 360-degree jumps from atan2',
            'largest change of Error between guesses 0.05 deg apart within 1 deg of the '
            'root: %s (cases 1-4), %s (cases 5-8), %s (cases 9-10) deg; 360-degree jumps '
            'per curve: %s' % (
                ', '.join('%.2g' % slopes[c] for c in (1, 2, 3, 4)),
                ', '.join('%.2g' % slopes[c] for c in (5, 6, 7, 8)),
                ', '.join('%.2g' % slopes[c] for c in (9, 10)),
                ', '.join('%d' % jumps[c] for c in sorted(jumps))),
            'residual asin f_b is smooth: largest change between samples 0.05 deg apart '
            '%.3f deg, no jumps' % smooth)


def claims(model, progress=None):
    """
    Recompute the rows of docs/reproduction.md: the paper's words and our numbers.

    :return: list of (claim, paper, ours_paper_method, ours_default) strings.
    """
    rows = [curves_claim(model)]
    worst_it, worst_err, missing, worst_default, poses = 0, 0.0, 0, 0.0, 0
    for case in (1, 2):
        for joint in ('theta1', 'theta4', 'theta6'):
            s = sweep(model, joint, case, 'a5zero', progress=progress)
            ok = ~np.isnan(s['paper_error_deg'])
            worst_it = max(worst_it, int(np.nanmax(s['paper_iterations'])))
            worst_err = max(worst_err, float(np.nanmax(s['paper_error_deg'][ok])))
            missing += int(s['guess_missing'].sum())
            poses += len(s['values_deg'])
            worst_default = max(worst_default, float(np.max(s['default_error_deg'])))
    rows.append(('theta1, theta4, theta6 swept -179..179 deg in cases 1 and 2, a5 = 0 guess',
                 'converges in <= 5 iterations, error < 1e-10 deg',
                 'at most %d iterations, worst error %.1e deg (%d of %d poses have no '
                 'a5 = 0 guess: its wrist centre is out of reach)'
                 % (worst_it, worst_err, missing, poses),
                 'worst error %.1e deg' % worst_default))
    values = np.round(np.arange(-120.0, 120.05, 0.1), 1)
    s = sweep(model, 'theta5', 1, 'a5zero', values_deg=values, progress=progress)
    wrong = s['values_deg'][~(s['paper_error_deg'] < 1e-6)]
    rows.append(('theta5 swept -120..120 deg (step 0.1) in case 1, a5 = 0 guess',
                 'an unexpected solution for theta5 between about -3 and 0 deg',
                 'not the configuration sought for theta5 in [%.1f, %.1f] deg (%d of %d '
                 'poses); exact elsewhere' % (wrong.min() + 0.0, wrong.max() + 0.0, len(wrong),
                                              len(s['values_deg'])),
                 'worst error %.1e deg' % float(np.max(s['default_error_deg']))))
    values = np.round(np.arange(-10.0, 10.05, 0.1), 1)
    s = sweep(model, 'theta5', 1, 'near', values_deg=values, progress=progress)
    err = np.nan_to_num(s['paper_error_deg'], nan=np.inf)
    away = values != 0.0
    i = int(np.argmax(np.where(away, err, -1.0)))
    at_zero = err[~away][0]
    rows.append(('theta5 swept -10..10 deg (step 0.1) in case 1, guess theta6 + 1 deg',
                 'worst error about 0.6 deg, for theta5 between -2 and -3 deg',
                 'worst error %.1e deg (at theta5 = %.1f deg) for theta5 != 0; at theta5 = 0 '
                 'exactly: %s' % (err[i], values[i] + 0.0,
                                  'no convergence (eqs. 12-13 divide by sin theta5 = 0)'
                                  if not np.isfinite(at_zero) else '%.1f deg' % at_zero),
                 'worst error %.1e deg' % float(np.max(s['default_error_deg']))))
    t6 = branch_roots(model, 1, -2.5)
    gaps = np.diff(t6)
    rows.append(("solutions on case 1's arm branch at theta5 = -2.5 deg (Figure 20)",
                 'four solutions, two of them 3 deg apart',
                 'n/a (finds one per start)',
                 '%d solutions, theta6 = %s deg; closest pair %.2f deg apart'
                 % (len(t6), ', '.join('%.2f' % v for v in t6),
                    float(gaps.min()) if len(gaps) else float('nan'))))
    return rows


def report_table(rows):
    """Format :func:`claims` as the Markdown table that docs/reproduction.md holds."""
    lines = ["| claim | the paper | ours, method='paper' | ours, default |",
             '|---|---|---|---|']
    lines += ['| %s | %s | %s | %s |' % row for row in rows]
    return '\n'.join(lines)
