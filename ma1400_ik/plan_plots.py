"""
Pictures of plans and of reach for the ``plan`` and ``reach`` commands (matplotlib, optional).

Joint angles are drawn in degrees (an output edge); everything computed stays in radians and
metres.
"""

import math

import numpy as np

#: The planes ``reach_grid`` knows: the two in-plane axes and the normal (x=0, y=1, z=2).
PLANES = {'xz': (0, 2, 1), 'xy': (0, 1, 2), 'yz': (1, 2, 0)}


def branch_changes(plan):
    """Waypoint indices i where the branch of i differs from that of i - 1 (both solved)."""
    return [i for i in range(1, len(plan.branch))
            if plan.ok[i] and plan.ok[i - 1] and plan.branch[i] != plan.branch[i - 1]]


def plan_figure(model, plan, path, title=''):
    """
    Draw the six joint curves of a plan against the waypoint index and save a PNG.

    Outside the joint limits is shaded; branch changes are dotted lines, breaks red lines.

    :return: ``path``.
    """
    from matplotlib.figure import Figure          # no pyplot: no display needed
    fig = Figure(figsize=(10, 7))
    axes = fig.subplots(3, 2, sharex=True).T.ravel()
    index = np.arange(len(plan.ok))
    changes = branch_changes(plan)
    lo, hi = np.degrees(model.qlim[:, 0]), np.degrees(model.qlim[:, 1])
    for j, ax in enumerate(axes):
        q = np.degrees(plan.q[:, j])
        pad = 0.08 * (hi[j] - lo[j])
        ax.set_ylim(lo[j] - pad, hi[j] + pad)
        ax.axhspan(lo[j] - pad, lo[j], color='0.85', lw=0)
        ax.axhspan(hi[j], hi[j] + pad, color='0.85', lw=0)
        for start, stop in plan.segments():
            ax.plot(index[start:stop], q[start:stop], '-', color='C0', lw=1.2)
        for i in changes:
            ax.axvline(i, color='C2', ls=':', lw=0.8)
        for i in plan.breaks.tolist():
            ax.axvline(i, color='C3', lw=1.2)
        ax.set_ylabel('%s (deg)' % model.joint_names[j])
    for ax in axes[[2, 5]]:
        ax.set_xlabel('waypoint')
    summary = '%s: %d/%d solved, %d break(s), %d branch change(s)' % (
        plan.status, int(plan.ok.sum()), len(plan.ok), plan.breaks.size, len(changes))
    fig.suptitle((title + '\n' if title else '') + summary + '   (grey: outside the limits; '
                 'red: break; green dotted: branch change)', fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    return path


def reach_grid(model, plane, step, R, offset=0.0, progress=None):
    """
    Count the solutions within the limits at each point of a grid over a plane of the base.

    :param plane: 'xz', 'xy' or 'yz'. :param step: grid spacing (m).
    :param R: ndarray (3, 3), the tool orientation in the base frame.
    :param offset: the plane's coordinate along its normal (m).
    :param progress: callable(iterable, total) wrapping the loop (a progress bar), or None.
    :return: (u (nu,) m, v (nv,) m, counts int (nv, nu)); a count includes every 2 pi
        winding within the limits, as the planner's nodes do.
    """
    a, b, normal = PLANES[plane]
    g = model.geometry
    reach = g.a1 + g.a2 + math.hypot(g.a3, g.d4) + g.a5 + g.d6
    reach += float(np.linalg.norm(model.T_flange_tool[:3, 3]))
    centre = model.T_base_dh[:3, 3] + model.T_base_dh[:3, 2] * g.d1
    u = np.arange(centre[a] - reach, centre[a] + reach + 0.5 * step, step)
    v = np.arange(centre[b] - reach, centre[b] + reach + 0.5 * step, step)
    counts = np.zeros((v.size, u.size), dtype=int)
    T = np.eye(4)
    T[:3, :3] = R
    T[normal, 3] = offset
    iv, iu = np.meshgrid(np.arange(v.size), np.arange(u.size), indexing='ij')
    Ts = np.repeat(T[None], iv.size, axis=0)
    Ts[:, a, 3], Ts[:, b, 3] = u[iu.ravel()], v[iv.ravel()]
    inside = np.linalg.norm(Ts[:, :3, 3] - centre, axis=1) <= reach   # beyond: out of reach
    cells = np.flatnonzero(inside)
    # One batch call per block of rows of the grid, so a progress bar can follow.
    blocks = np.array_split(cells, max(1, min(v.size, cells.size)))
    loop = blocks if progress is None else progress(blocks, len(blocks))
    flat = counts.reshape(-1)
    for block in loop:
        flat[block] = model.ik_all_many(Ts[block])[1]
    return u, v, counts


def reach_figure(u, v, counts, plane, path, title=''):
    """Draw a reach map (solutions per grid point) and save a PNG; return ``path``."""
    from matplotlib.colors import BoundaryNorm
    from matplotlib.figure import Figure
    import matplotlib
    fig = Figure(figsize=(7, 6))
    ax = fig.subplots()
    top = max(1, int(counts.max()))
    cmap = matplotlib.colormaps['viridis'].resampled(top)
    cmap.set_under('white')
    norm = BoundaryNorm(np.arange(0.5, top + 1.5), cmap.N)
    step = u[1] - u[0] if u.size > 1 else 1.0
    extent = (u[0] - step / 2, u[-1] + step / 2, v[0] - step / 2, v[-1] + step / 2)
    image = ax.imshow(np.where(counts == 0, -1, counts), origin='lower', extent=extent,
                      cmap=cmap, norm=norm, interpolation='nearest')
    bar = fig.colorbar(image, ax=ax, ticks=np.arange(1, top + 1))
    bar.set_label('solutions within the limits (windings counted)')
    ax.set_xlabel('%s (m)' % plane[0])
    ax.set_ylabel('%s (m)' % plane[1])
    ax.set_aspect('equal')
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    return path
