"""
The figures of docs/reproduction.md (matplotlib, an optional extra: ``pip install .[plots]``).

Each function writes PNG files into ``out`` and returns their paths. Axes in degrees, as in
the paper; errors on a log scale where the paper uses one.
"""

import math
import os

from matplotlib.figure import Figure      # no pyplot: no display or backend state needed
import numpy as np

from .reproduce import CASES_DEG, error_curve, sweep

_FLOOR = 1e-16     # errors are drawn no lower than this on log axes


def error_figures(model, cases, out):
    """Figures 2-11: Error(t6g) of the paper beside the default method's residual."""
    os.makedirs(out, exist_ok=True)
    t = np.arange(-180.0, 180.0, 0.25)
    paths = []
    for case in cases:
        e, f = error_curve(model, case, t)
        fig = Figure(figsize=(7, 6))
        ax1, ax2 = fig.subplots(2, 1, sharex=True)
        ax1.plot(t, e, '.', ms=2, label='paper: Error(t6g) = Inv_g(t6g) - t6g')
        ax1.axhline(0.0, color='k', lw=0.5)
        ax1.set_ylabel('Error (deg)')
        ax1.legend(loc='upper right', fontsize=8)
        ax2.plot(t, f, '-', color='C1', label='default: asin f_b(t6), f_b = z3 . (x5 x w)')
        ax2.axhline(0.0, color='k', lw=0.5)
        ax2.axvline(CASES_DEG[case][5], color='C2', lw=0.8, ls='--', label='true theta6')
        ax2.set_xlabel('theta6 guess (deg)')
        ax2.set_ylabel('residual (deg)')
        ax2.legend(loc='upper right', fontsize=8)
        angles = ', '.join('%g' % v for v in CASES_DEG[case])
        ax1.set_title('Case %d: theta = (%s) deg' % (case, angles))
        path = os.path.join(out, 'error_case%02d.png' % case)
        fig.tight_layout()
        fig.savefig(path, dpi=110)
        paths.append(path)
    return paths


def sweep_figure(model, joint, case, guess, out, progress=None):
    """Figures 12-19: error (log) and iterations along a swept joint, both methods."""
    os.makedirs(out, exist_ok=True)
    s = sweep(model, joint, case, guess, progress=progress)
    v = s['values_deg']
    fig = Figure(figsize=(7, 6))
    ax1, ax2 = fig.subplots(2, 1, sharex=True)
    ax1.semilogy(v, np.maximum(s['paper_error_deg'], _FLOOR), '.', ms=3,
                 label="method='paper' (%s guess)" % guess)
    ax1.semilogy(v, np.maximum(s['default_error_deg'], _FLOOR), '.', ms=3,
                 label='default (nearest of all solutions)')
    ax1.set_ylabel('joint error (deg)')
    ax1.legend(fontsize=8)
    ax2.plot(v, s['paper_iterations'], '.', ms=3, label="method='paper'")
    ax2.set_xlabel('%s (deg)' % joint)
    ax2.set_ylabel('iterations')
    ax2.legend(fontsize=8)
    ax1.set_title('Sweep of %s in case %d, %s guess' % (joint, case, guess))
    path = os.path.join(out, 'sweep_%s_case%d_%s.png' % (joint, case, guess))
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    return path


def solutions_figure(model, out, poses=3000):
    """All solutions of one pose, and how many solutions random poses have."""
    os.makedirs(out, exist_ok=True)
    q = np.radians(CASES_DEG[1])
    S = model.ik_all(model.fk(q), within_limits=False)
    fig = Figure(figsize=(11, 4.5))
    ax1, ax2 = fig.subplots(1, 2)
    for k, s in enumerate(S):
        b = model.branch_of(s)
        ax1.plot(range(1, 7), np.degrees(s), 'o-', label='%s/%s/%s' % (
            b['shoulder'], b['elbow'], b['wrist']))
    ax1.set_xticks(range(1, 7))
    ax1.set_xticklabels(['theta%d' % i for i in range(1, 7)])
    ax1.set_ylabel('joint value (deg)')
    ax1.set_title('All %d solutions of the case 1 pose' % len(S))
    ax1.legend(fontsize=7)
    rng = np.random.default_rng(0)
    counts = [len(model.ik_all(model.fk(x), within_limits=False))
              for x in rng.uniform(-math.pi, math.pi, size=(poses, 6))]
    ax2.hist(counts, bins=np.arange(-0.5, 17.5, 1.0), rwidth=0.8)
    ax2.set_xlabel('number of IK solutions')
    ax2.set_ylabel('poses')
    ax2.set_title('%d random reachable poses: mean %.2f solutions' % (poses, np.mean(counts)))
    path = os.path.join(out, 'all_solutions.png')
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    return path


def all_figures(model, out, progress_factory=lambda label: None):
    """Every figure of docs/reproduction.md."""
    paths = error_figures(model, range(1, 11), out)
    for joint, case, guess in (('theta1', 1, 'a5zero'), ('theta4', 1, 'a5zero'),
                               ('theta6', 1, 'a5zero'), ('theta1', 2, 'a5zero'),
                               ('theta4', 2, 'a5zero'), ('theta6', 2, 'a5zero'),
                               ('theta5', 1, 'a5zero'), ('theta5', 1, 'near')):
        paths.append(sweep_figure(model, joint, case, guess, out,
                                  progress_factory('%s case %d' % (joint, case))))
    paths.append(solutions_figure(model, out))
    return paths
