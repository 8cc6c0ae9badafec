"""The spatial arm (the UR5) drawn in 3-D: snapshots of a run over its tool and reference paths, with
the tool frame's axes, and an animated GIF.

A table is a run's time series as a dict column -> array (timeseries.csv read back, or the full-rate
table of harness.core.run.execute): time [s], joint{i}_x, joint{i}_y, joint{i}_z [m] (the origin of
joint i's frame in the base frame, i = 1..N), x, y, z [m] (the tool point), qw, qx, qy, qz (the tool
frame's orientation, a unit quaternion, rotating v as q v q*), x_ref, y_ref, z_ref [m]. Only the
table's columns are used: the arm is drawn as a polyline from the base origin through the joint
origins to the tool point.
"""

import numpy as np

from . import arm
from .plotting import pyplot, save, status_note, style
from .ur5_section import label

VIEW = (24.0, -58.0)   # elevation, azimuth [deg]: the arm from the front-left, a little from above
AXIS_COLORS = ("#D62728", "#2CA02C", "#1F77B4")   # the tool frame's x, y, z: red, green, blue
AXIS_SHARE = 0.12      # a tool axis arrow's length as a share of the drawn box's side
# the gids of a snapshot's polyline, a tool axis arrow and a reference axis arrow (the tests count them)
SNAPSHOT_GID, TOOL_AXIS_GID, REFERENCE_AXIS_GID = "arm-snapshot", "tool-axis", "reference-axis"


def joint_count(table):
    """N, the number of consecutive joint1_x..jointN_x columns; 0 for a table of a planar arm."""
    n = 0
    while table is not None and all(f"joint{n + 1}_{c}" in table for c in "xyz"):
        n += 1
    return n


DRAWN = ("time", "x", "y", "z", "qw", "qx", "qy", "qz")   # with the joint origins, what a 3-D drawing reads


def missing_columns(table):
    """The columns a 3-D drawing needs that table lacks (joint1_x.. as "joint origins")."""
    return ([] if joint_count(table) else ["joint origins"]) + [c for c in DRAWN if c not in table]


def _col(table, name, rows=None):
    """A column as floats, NaN where it is not finite or absent."""
    n = len(table["time"])
    v = np.asarray(table[name], dtype=float) if name in table else np.full(n, np.nan)
    v = np.where(np.isfinite(v), v, np.nan)
    return v if rows is None else v[rows]


def polyline(table):
    """(finite-row mask, time [s], points (rows, N + 2, 3) [m]): the base origin, the N joint origins
    and the tool point of each row whose time and points are all finite."""
    n = joint_count(table)
    if missing_columns(table):
        raise ValueError("the table has no joint origins joint1_x/y/z.. with x, y, z and qw..qz: no spatial "
                         "arm to draw")
    t = np.asarray(table["time"], dtype=float)
    cols = [[f"joint{i}_{c}" for c in "xyz"] for i in range(1, n + 1)] + [["x", "y", "z"]]
    pts = np.stack([np.stack([_col(table, c) for c in xyz], axis=-1) for xyz in cols], axis=1)
    pts = np.concatenate([np.zeros((len(t), 1, 3)), pts], axis=1)
    ok = np.isfinite(t) & np.isfinite(pts).all(axis=(1, 2))
    return ok, t[ok], pts[ok]


def rotation(qw, qx, qy, qz):
    """Rotation matrices (rows, 3, 3) of quaternions (w, x, y, z), normalised first; column k is the
    tool frame's k-th axis in the base frame. A non-finite or zero quaternion gives NaN."""
    from scipy.spatial.transform import Rotation

    q = np.stack([np.asarray(a, dtype=float) for a in (qw, qx, qy, qz)], axis=-1)
    good = np.isfinite(q).all(axis=-1) & (np.abs(q).sum(axis=-1) > 0.0)
    out = np.full(q.shape[:-1] + (3, 3), np.nan)
    if good.any():
        out[good] = Rotation.from_quat(q[good], scalar_first=True).as_matrix()
    return out


def _box(ax, points):
    """Equal-scale cubic limits [m] around the finite points (k, 3) and the base; returns the side [m]."""
    pts = np.vstack([np.asarray(points, dtype=float).reshape(-1, 3), np.zeros((1, 3))])
    pts = pts[np.isfinite(pts).all(axis=1)]
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    centre, half = (lo + hi) / 2, max(float(np.max(hi - lo)) / 2 * 1.08, 0.05)
    for setter, c in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), centre):
        setter(c - half, c + half)
    ax.set_box_aspect((1, 1, 1))
    ax.view_init(*VIEW)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    return 2 * half


def _tool_axes(ax, origin, rot, length, alpha=1.0, lw=1.4, ls="-", gid=TOOL_AXIS_GID):
    """A frame's three axes as short arrows from origin [m] (rot: 3 x 3, columns the axes)."""
    for k in range(3):
        ax.quiver(*origin, *(rot[:, k] * length), color=AXIS_COLORS[k], lw=lw, alpha=alpha, ls=ls,
                  arrow_length_ratio=0.25).set_gid(gid)


def _paths(ax, table, color):
    """The reference path (thin grey) and the tool path (run colour) [m]; returns their points (k, 3)."""
    rows = arm.thinned_rows(len(table["time"]))
    ref = np.stack([_col(table, c, rows) for c in ("x_ref", "y_ref", "z_ref")], axis=-1)
    tool = np.stack([_col(table, c, rows) for c in ("x", "y", "z")], axis=-1)
    ax.plot(*ref.T, label="reference", **arm.REF_LINE)
    ax.plot(*tool.T, color=color, lw=1.0, alpha=0.85, label="tool path")
    return np.vstack([ref, tool])


def _reference_frame(ax, table, row, length):
    """The reference pose at a row: a cross at p_d and its frame's axes, thin and dashed, in the axes'
    colours (where the table has the reference orientation)."""
    p = [_col(table, c)[row] for c in ("x_ref", "y_ref", "z_ref")]
    if not np.isfinite(p).all():
        return
    ax.plot(*([v] for v in p), "+", color="k", ms=9, mew=1.5, ls="none", label="reference pose")
    q = [_col(table, c + "_ref")[row:row + 1] for c in ("qw", "qx", "qy", "qz")]
    if np.isfinite(q).all() and np.any(q):
        _tool_axes(ax, p, rotation(*q)[0], length, alpha=0.6, lw=0.9, ls="--", gid=REFERENCE_AXIS_GID)


def _panel(ax, name, table, color, instants, title=True):
    """One run's panel (a table with a finite row): the paths, the arm at the instants (fading), the
    tool axes at each, the reference pose at the last."""
    ok, t, pts = polyline(table)
    rows = arm.rows_at(t, instants)
    rot = rotation(*(_col(table, c)[ok] for c in ("qw", "qx", "qy", "qz")))
    side = _box(ax, np.vstack([_paths(ax, table, color)] + [pts[row] for row in rows]))
    _reference_frame(ax, table, np.flatnonzero(ok)[rows[-1]], AXIS_SHARE * side)
    for k, row in enumerate(rows):
        share = arm.FADE_FROM + (1 - arm.FADE_FROM) * (k / max(len(rows) - 1, 1))
        line, = ax.plot(*pts[row].T, "-o", color=arm.faded(color, share), lw=2.4, ms=3.5,
                        label="arm (darker = later)" if k == len(rows) - 1 else None)
        line.set_gid(SNAPSHOT_GID)
        if np.isfinite(rot[row]).all():   # a NaN orientation (a run that overflowed) has no axes to draw
            _tool_axes(ax, pts[row, -1], rot[row], AXIS_SHARE * side, alpha=0.35 + 0.65 * share)
        ax.text(*pts[row, -1], f" {t[row]:.3g} s", fontsize=7, color="0.25")
    ax.plot([0], [0], [0], marker="s", ms=6, color="k", ls="none", label="base")
    if title:
        ax.set_title(f"{label(name)}, {pts.shape[1] - 2} joints", fontsize=10)
    ax.legend(loc="upper left", fontsize=7, framealpha=0.85)


def fig_snapshots(path, runs, instants=arm.SNAPSHOTS, title=None):
    """The arm at a few instants over the reference and tool paths, one 3-D panel per run, with the
    tool frame's axes (x red, y green, z blue) at each snapshot; later snapshots darker.

    runs: (label, table) pairs (a controller name picks its report colour); instants: a count of evenly
    spaced instants or times [s]; the reference pose at the last instant: a cross and its axes, dashed.
    Returns path; ValueError if a table has no spatial arm or no finite row. One run: its panel has no
    title of its own (title says it).
    """
    for name, table in runs:
        if not polyline(table)[1].size:
            raise ValueError(f"{name}: no row with finite time, joint origins and tool point: nothing to draw")
    plt = pyplot()
    fig = plt.figure(figsize=(5.6 * len(runs), 5.4))
    for i, (name, table) in enumerate(runs):
        ax = fig.add_subplot(1, len(runs), i + 1, projection="3d")
        _panel(ax, name, table, style(name, i)["color"], instants, title=len(runs) > 1 or not title)
    if title:
        fig.suptitle(title, fontsize=12)
    fig.subplots_adjust(left=0.02, right=0.96, bottom=0.04, top=0.88 if title else 0.93, wspace=0.1)
    save(fig, path)
    return path


def _freeze(fig, ax, moving):
    """Draw the figure once and put that picture behind ax, keeping only the moving artists on it (the
    view does not change, so the projection of the still artists does not either): a frame is then a
    few lines, not the axes' panes, ticks and legend."""
    fig.canvas.draw()
    picture = np.asarray(fig.canvas.buffer_rgba()).copy()
    for artist in list(ax.lines) + list(ax.texts) + list(ax.collections) + [ax.get_legend(), ax.title]:
        if artist is not None and artist not in moving:
            artist.set_visible(False)
    ax.set_axis_off()
    ax.patch.set_visible(False)   # a 3-D axes draws its background even with its axis off
    fig.patch.set_visible(False)
    fig.figimage(picture, zorder=-1, origin="upper")


def animate(path, table, fps=25, duration=None, title=None):
    """Write an animated GIF of the spatial arm: the links, the tool trail so far, the reference path and
    the tool frame's axes. fps: frames per second; duration: the GIF's length [s] (default: the run's, in
    real time); the frame count is capped at harness.report.arm.MAX_FRAMES. Returns the number of frames.
    """
    from matplotlib.animation import FuncAnimation, PillowWriter

    ok, t, pts = polyline(table)
    if t.size == 0:
        raise ValueError("the table has no row with finite time, joint origins and tool point: nothing to animate")
    frames = arm.frame_rows(t, fps, duration)
    keep = np.union1d(arm.thinned_rows(t.size), frames)
    frames = np.searchsorted(keep, frames)
    t, pts = t[keep], pts[keep]
    rows = np.flatnonzero(ok)[keep]
    ref = np.stack([_col(table, c, rows) for c in ("x_ref", "y_ref", "z_ref")], axis=-1)
    rot = rotation(*(_col(table, c, rows) for c in ("qw", "qx", "qy", "qz")))
    plt = pyplot()
    fig = plt.figure(figsize=(5.0, 5.0), dpi=arm.GIF_DPI)
    ax = fig.add_subplot(projection="3d")
    color = style("cv_smc")["color"]
    ax.plot(*ref.T, label="reference", **arm.REF_LINE)
    trail, = ax.plot([], [], [], color=color, lw=1.2, label="tool trail")
    target, = ax.plot([], [], [], "x", color="0.2", ms=7, label="reference now")
    link, = ax.plot([], [], [], "-o", color="k", lw=2.5, ms=4, mfc=color, label="arm")
    axes = [ax.plot([], [], [], color=c, lw=1.6)[0] for c in AXIS_COLORS]
    ax.plot([0], [0], [0], marker="s", ms=6, color="k", ls="none")
    clock = ax.text2D(0.02, 0.97, "", transform=ax.transAxes, va="top", fontsize=9)
    length = AXIS_SHARE * _box(ax, np.vstack([ref, pts.reshape(-1, 3)]))
    ax.set_title(title or "spatial arm", fontsize=10)
    ax.legend(loc="lower left", fontsize=7, framealpha=0.85)
    fig.subplots_adjust(left=0.0, right=0.97, bottom=0.02, top=0.93)
    _freeze(fig, ax, [link, trail, target, clock] + axes)

    def draw(row):
        link.set_data_3d(*pts[row].T)
        trail.set_data_3d(*pts[:row + 1, -1].T)
        target.set_data_3d(*ref[row:row + 1].T)
        for k, line in enumerate(axes):
            line.set_data_3d(*np.stack([pts[row, -1], pts[row, -1] + rot[row, :, k] * length]).T)
        clock.set_text(f"t = {t[row]:.2f} s")
        return [link, trail, target, clock] + axes

    FuncAnimation(fig, draw, frames=list(frames), blit=False).save(str(path), writer=PillowWriter(fps=fps),
                                                                  dpi=arm.GIF_DPI)
    plt.close(fig)
    return len(frames)


def fig_run_snapshots(job):
    """A report's 3-D snapshot job (harness.report.figure_plan.FigureJob): fig_snapshots of the
    saved runs that have a spatial arm in their time series; returns the path, or None if none has."""
    from ..core import arms, series

    drawable, notes = [], ""
    for rid, axes, folder in job.runs:
        run = series.load_run(folder, rid, axes)
        ts, arm = run.timeseries, arms.of_run(run.scenario)
        if (ts is not None and arm is not None and arm.three_d and len(ts.get("time", ())) >= 2
                and not missing_columns(ts) and polyline(ts)[1].size):
            drawable.append((axes["controller"], ts))
            notes += status_note(run)
    title = job.title + (notes if len(drawable) == 1 else "")   # one run: its status in the title
    return fig_snapshots(job.path, drawable, title=title) if drawable else None
