"""The arm itself, drawn: stick-figure snapshots of a run and an animated GIF, for 2 and 3 links.

A table is a run's time series as a dict column -> array (timeseries.csv read back, or the
full-rate table of harness.core.run.execute): time [s], theta1..thetaN [rad] (relative joint
angles: link i's absolute angle is theta1 + ... + theta_i), x, y, x_ref, y_ref [m]. The number of
links N is that of the table's theta columns; the link lengths [m] come from the run's [plant].
"""

import numpy as np

from .plotting import label, pyplot, save, style

MAX_FRAMES = 250   # a 400 x 400 px GIF frame is ~7 kB here: 250 keep an animation under ~2 MB
SNAPSHOTS = 5
GIF_DPI = 80
MAX_POINTS = 2500  # of a drawn path
REF_LINE = {"color": "0.45", "lw": 0.9, "ls": "-"}   # thin: the arm and the TCP path are the subject
FADE_FROM = 0.25   # the earliest snapshot's share of the run colour (the rest white)


def joint_positions(thetas, lengths):
    """Base, joints and TCP as complex positions [m], shape (N+1, rows).

    thetas: N relative joint angles [rad], an (N, rows) array or N arrays (or N scalars);
    lengths: N link lengths [m]. Row 0 is the base (0), row N the TCP z = sum l_i e^{j phi_i}.
    """
    lengths = np.asarray(lengths, dtype=float)
    thetas = np.asarray(thetas, dtype=float)
    thetas = thetas[:, None] if thetas.ndim == 1 else thetas   # N scalars: one pose
    if thetas.ndim != 2 or thetas.shape[0] != lengths.size:
        raise ValueError(f"{thetas.shape[0]} joint angles but {lengths.size} link lengths")
    phi = np.cumsum(thetas, axis=0)   # absolute link angles from the relative joint angles
    links = lengths[:, None] * np.exp(1j * phi)
    return np.vstack([np.zeros((1, phi.shape[1]), dtype=complex), np.cumsum(links, axis=0)])


def joint_count(table):
    """N, the number of consecutive theta1..thetaN columns of a table; ValueError if it has none."""
    n = 0
    while table is not None and f"theta{n + 1}" in table:
        n += 1
    if n == 0:
        raise ValueError("the table has no joint angle columns theta1..thetaN: no arm to draw")
    return n


def plant_lengths(plant):
    """The link lengths l1..lN [m] of a scenario's [plant] table (N = its `links`, default 2)."""
    return [float(plant[f"l{i}"]) for i in range(1, int(plant.get("links", 2)) + 1)]


def _arm(table, lengths):
    """(finite-row mask, time [s], positions (N+1, rows) [m]) over the rows whose time and angles are
    all finite (a run whose state overflowed keeps its finite part)."""
    n = joint_count(table)
    if len(lengths) != n:
        raise ValueError(f"the table has {n} joints but {len(lengths)} link lengths were given")
    t = np.asarray(table["time"], dtype=float)
    thetas = np.array([np.asarray(table[f"theta{i}"], dtype=float) for i in range(1, n + 1)])
    ok = np.isfinite(t) & np.isfinite(thetas).all(axis=0)
    return ok, t[ok], joint_positions(thetas[:, ok], lengths)


def rows_at(t, instants):
    """Row indices nearest to the given times [s], or to `instants` evenly spaced ones if an int."""
    if np.isscalar(instants):
        instants = np.linspace(t[0], t[-1], int(instants))
    instants = np.asarray(instants, dtype=float)
    idx = np.clip(np.searchsorted(t, instants), 0, len(t) - 1)
    before = np.maximum(idx - 1, 0)   # searchsorted gives the row at or after: the one before may be nearer
    closer = np.abs(t[before] - instants) < np.abs(t[idx] - instants)
    return np.where(closer, before, idx)


def _column(table, name):
    """A column as floats with NaN for every non-finite value (a gap in a line, not an infinite axis);
    all NaN if the table lacks it."""
    v = np.asarray(table[name] if name in table else np.full(len(table["time"]), np.nan), dtype=float)
    return np.where(np.isfinite(v), v, np.nan)


def faded(color, share):
    """The colour mixed with white: share 1 is the colour itself, 0 white."""
    from matplotlib.colors import to_rgb

    return tuple(1 - share * (1 - c) for c in to_rgb(color))


def _limits(ax, points, reach):
    """Equal-scale square limits [m] around the base and the finite points (complex); reach [m], the
    sum of the link lengths, sets the margin and the view when there is no point."""
    pts = np.append(np.ravel(points), 0j)
    pts = pts[np.isfinite(pts)]
    if pts.size == 1:
        pts = np.array([-reach - 1j * reach, reach + 1j * reach])
    cx, cy = (pts.real.min() + pts.real.max()) / 2, (pts.imag.min() + pts.imag.max()) / 2
    half = max(np.ptp(pts.real), np.ptp(pts.imag)) / 2 * 1.1 + 0.01 * reach
    ax.set_xlim(cx - half, cx + half)
    ax.set_ylim(cy - half, cy + half)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")


def thinned_rows(n):
    """At most ~MAX_POINTS row indices of n, evenly spaced, the last one kept (a path's end): a
    full-rate table has ~10^5 rows, and a line needs far fewer."""
    return np.unique(np.append(np.arange(0, n, -(-n // MAX_POINTS)), n - 1)) if n else np.zeros(0, int)


def _paths(ax, table, color):
    """Draw the reference (thin grey) and the TCP path (run colour) [m]; returns their points (complex)."""
    rows = thinned_rows(len(table["time"]))
    ref = (_column(table, "x_ref") + 1j * _column(table, "y_ref"))[rows]
    tcp = (_column(table, "x") + 1j * _column(table, "y"))[rows]
    ax.plot(ref.real, ref.imag, label="reference", **REF_LINE)
    ax.plot(tcp.real, tcp.imag, color=color, lw=1.0, alpha=0.8, label="TCP path")
    return np.concatenate([ref, tcp])


def fig_snapshots(path, runs, lengths, instants=SNAPSHOTS, title=None):
    """Stick figures of the arm at a few instants over the reference and TCP paths, one panel per run.

    runs: (label, table) pairs (a controller name as label picks its report colour); lengths: the N
    link lengths [m]; instants: a count of evenly spaced instants over each run, or times [s]. Later
    snapshots are drawn darker. Returns path.
    """
    plt = pyplot()
    fig, axes = plt.subplots(1, len(runs), figsize=(4.6 * len(runs), 4.8), squeeze=False)
    arms = [_arm(table, lengths)[1:] for _, table in runs]
    reach = float(np.sum(lengths))
    shown = []
    for i, (ax, (name, table), (t, z)) in enumerate(zip(axes[0], runs, arms)):
        color = style(name, i)["color"]
        shown.append(_paths(ax, table, color))
        rows = rows_at(t, instants) if t.size else []
        for k, row in enumerate(rows):
            share = FADE_FROM + (1 - FADE_FROM) * (k / max(len(rows) - 1, 1))
            ax.plot(z[:, row].real, z[:, row].imag, "-o", color=faded(color, share), lw=2.2, ms=4,
                    label="arm (darker = later)" if k == len(rows) - 1 else None)
            ax.annotate(f"{t[row]:.3g} s", (z[-1, row].real, z[-1, row].imag), xytext=(4, 4),
                        textcoords="offset points", fontsize=7, color="0.25")
            shown.append(z[:, row])
        ax.plot(0, 0, marker="s", ms=6, color="k", ls="none", label="base")
        ax.set_title(f"{label(name)}, {len(lengths)} links")
        ax.legend(loc="best", fontsize=7, framealpha=0.85)
    for ax in axes[0]:  # one scale for every panel, so the runs compare by eye
        _limits(ax, np.concatenate([np.ravel(s) for s in shown]) if shown else [], reach)
    if title:
        fig.suptitle(title, fontsize=12)
    fig.tight_layout()
    save(fig, path)
    return path


def frame_rows(t, fps, duration):
    """Rows of the table for the GIF's frames: real time at fps [1/s] (or the run squeezed into
    duration [s] of GIF), at most MAX_FRAMES, the first and last rows included."""
    if fps <= 0:
        raise ValueError(f"fps = {fps!r} must be > 0")
    span = float(t[-1] - t[0])
    count = round(duration * fps) if duration is not None else int(span * fps) + 1
    return rows_at(t, max(1, min(MAX_FRAMES, count)))


def _freeze(fig, ax, moving):
    """Draw the figure once and put that picture behind ax, keeping only the moving artists on it.

    Matplotlib redraws every tick label and the legend of a frame (three times a frame, in
    FuncAnimation.save): most of a GIF's time. The frozen picture makes a frame a few lines.
    """
    fig.canvas.draw()
    picture = np.asarray(fig.canvas.buffer_rgba()).copy()
    for artist in list(ax.lines) + list(ax.texts) + [ax.get_legend(), ax.title]:
        if artist is not None and artist not in moving:
            artist.set_visible(False)
    ax.set_axis_off()   # the position stays: the limits and the figure size do not change
    fig.figimage(picture, zorder=-1, origin="upper")   # pixel for pixel: the GIF's dpi is the figure's


def animate(path, table, lengths, fps=25, duration=None, title=None):
    """Write an animated GIF of the arm: links and joints, the TCP trail so far, the reference.

    table: a run's time series (dict column -> array); lengths: its N link lengths [m]; fps: GIF
    frames per second; duration: the GIF's length [s] (default: the run's, in real time). The frame
    count is capped at MAX_FRAMES (then the run plays faster). Returns the number of frames.
    """
    from matplotlib.animation import FuncAnimation, PillowWriter

    ok, t, z = _arm(table, lengths)
    if t.size == 0:
        raise ValueError("the table has no row with finite time and joint angles: nothing to animate")
    frames = frame_rows(t, fps, duration)
    keep = np.union1d(thinned_rows(t.size), frames)   # the rows drawn: a thinned trail and every frame's own
    frames = np.searchsorted(keep, frames)
    t, z = t[keep], z[:, keep]
    tcp = (_column(table, "x") + 1j * _column(table, "y"))[ok][keep]
    ref = (_column(table, "x_ref") + 1j * _column(table, "y_ref"))[ok][keep]
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(5.0, 5.0), dpi=GIF_DPI)   # 400 x 400 px
    color = style("cv_smc")["color"]
    ax.plot(ref.real, ref.imag, label="reference", **REF_LINE)
    trail, = ax.plot([], [], color=color, lw=1.2, label="TCP trail")
    target, = ax.plot([], [], "x", color="0.2", ms=7, label="reference now")
    arm, = ax.plot([], [], "-o", color="k", lw=2.5, ms=5, mfc=color, label="arm")
    ax.plot(0, 0, marker="s", ms=6, color="k", ls="none")
    clock = ax.text(0.02, 0.97, "", transform=ax.transAxes, va="top", fontsize=9)
    _limits(ax, np.concatenate([ref, tcp, z.ravel()]), float(np.sum(lengths)))
    ax.set_title(title or f"{len(lengths)}-link arm", fontsize=10)
    ax.legend(loc="lower left", fontsize=7, framealpha=0.85)
    fig.tight_layout()
    _freeze(fig, ax, (arm, trail, target, clock))

    def draw(row):
        arm.set_data(z[:, row].real, z[:, row].imag)
        trail.set_data(tcp.real[:row + 1], tcp.imag[:row + 1])
        target.set_data([ref.real[row]], [ref.imag[row]])
        clock.set_text(f"t = {t[row]:.2f} s")
        return arm, trail, target, clock

    FuncAnimation(fig, draw, frames=list(frames), blit=False).save(str(path), writer=PillowWriter(fps=fps),
                                                                  dpi=GIF_DPI)
    plt.close(fig)
    return len(frames)


def fig_run_snapshots(job):
    """A report's snapshot job (harness.report.figure_plan.FigureJob): fig_snapshots of the
    saved runs (controllers in the report's order), lengths from their scenario.toml; returns the path,
    or None if no run has a time series of its arm to draw."""
    from ..core import series

    drawable = []
    for rid, axes, folder in job.runs:
        run = series.load_run(folder, rid, axes)
        ts, plant = run.timeseries, run.scenario.get("plant") or {}
        if ts is None or len(ts.get("time", ())) < 2 or "theta1" not in ts:
            continue
        try:
            drawable.append((axes["controller"], ts, plant_lengths(plant)))
        except (KeyError, TypeError, ValueError):  # a scenario without its lengths: nothing to draw to scale
            continue
    if not drawable:
        return None
    # one figure draws one arm: the runs of the group share their plant's lengths (variants of masses only)
    lengths = drawable[0][2]
    runs = [(name, ts) for name, ts, ls in drawable if ls == lengths]
    return fig_snapshots(job.path, runs, lengths, title=job.title)
