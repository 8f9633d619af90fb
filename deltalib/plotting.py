"""Drawing the robot and plotting responses (matplotlib).

Figures use millimetres on their axes, whatever the SI units inside deltalib.
"""

from __future__ import annotations

from typing import Any

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from matplotlib.ticker import MaxNLocator
from numpy.typing import ArrayLike, NDArray

from .kinematics import UnreachableError, elbow_positions, fk, ik, platform_joints, sample_workspace
from .robot import DeltaRobot

__all__ = ["ARM_COLORS", "animate_robot", "animation_html", "draw_robot", "draw_robot_side",
           "pose_explorer",
           "pose_message"]

#: One colour per arm, used in every figure of the book.
ARM_COLORS: tuple[str, str, str] = ("tab:blue", "tab:orange", "tab:green")


def _triangle(points: np.ndarray) -> np.ndarray:
    return np.vstack([points, points[:1]])


def draw_robot(
    robot: DeltaRobot,
    theta: ArrayLike | None = None,
    *,
    p: ArrayLike | None = None,
    ax: Axes | None = None,
    labels: bool = True,
    alpha: float = 1.0,
    title: str | None = None,
) -> Axes:
    """Draw the robot in 3-D: base, upper arms, forearms and platform.

    Give either the joint angles ``theta`` or the platform position ``p`` (the other
    is computed with :func:`~deltalib.kinematics.fk` or
    :func:`~deltalib.kinematics.ik`). With neither, the robot is drawn at
    ``theta = (0, 0, 0)``.

    Parameters
    ----------
    robot : DeltaRobot
        The robot.
    theta : array_like, shape (3,), optional
        Joint angles in rad.
    p : array_like, shape (3,), optional
        Platform centre in m (used if ``theta`` is None).
    ax : matplotlib Axes with ``projection="3d"``, optional
        Where to draw; a new figure is made if None.
    labels : bool, default True
        Label the axes (in mm) and the arms.
    alpha : float, default 1.0
        Opacity, to overlay several poses.
    title : str, optional
        Axes title.

    Returns
    -------
    matplotlib.axes.Axes
        The 3-D axes drawn on.

    Raises
    ------
    ValueError
        If both ``theta`` and ``p`` are given, or the pose is unreachable
        (:class:`~deltalib.kinematics.UnreachableError`).
    """
    if theta is not None and p is not None:
        raise ValueError("give theta or p, not both")
    if theta is None:
        theta = np.zeros(3) if p is None else ik(robot, p, check_limits=False)
    theta = np.asarray(theta, dtype=float)
    pos = fk(robot, theta)
    if ax is None:
        fig = plt.figure(figsize=(5.5, 5))
        ax = fig.add_subplot(projection="3d")
    mm = 1e3
    base = robot.base_joints
    elbows = elbow_positions(robot, theta)
    pj = platform_joints(robot, pos)
    kw: dict[str, Any] = {"alpha": alpha}
    # base triangle through the joints (drawn as the circle's inscribed triangle)
    t = _triangle(base) * mm
    ax.plot(t[:, 0], t[:, 1], t[:, 2], color="0.3", lw=2.5, **kw)
    ang = np.linspace(0, 2 * np.pi, 61)
    ax.plot(robot.base_radius * mm * np.cos(ang), robot.base_radius * mm * np.sin(ang),
            0 * ang, color="0.6", lw=0.8, ls=":", **kw)
    for i in range(3):
        c = ARM_COLORS[i]
        b, e, q = base[i] * mm, elbows[i] * mm, pj[i] * mm
        ax.plot(*zip(b, e, strict=True), color=c, lw=4, solid_capstyle="round", **kw)
        ax.plot(*zip(e, q, strict=True), color=c, lw=1.5, **kw)
        ax.scatter(*b, color="k", s=18, **kw)
        ax.scatter(*e, color=c, s=22, **kw)
        if labels:
            ax.text(*(b + np.array([0, 0, 25])), f"{i + 1}", color=c, fontsize=10,
                    fontweight="bold")
    tp = _triangle(pj) * mm
    ax.plot(tp[:, 0], tp[:, 1], tp[:, 2], color="k", lw=2, **kw)
    ax.scatter(*(pos * mm), color="crimson", s=30, marker="x", **kw)
    if labels:
        ax.set_xlabel("x [mm]")
        ax.set_ylabel("y [mm]")
        ax.set_zlabel("z [mm]")
    # the box holds the whole robot at this pose (poses near the workspace's rim reach
    # beyond the elbows' circle at theta = 0)
    horizontal = np.vstack([base, elbows, pj])[:, :2]
    span = 1.05 * max(robot.base_radius + robot.upper_arm,
                      float(np.abs(horizontal).max())) * mm
    ax.set_xlim(-span, span)
    ax.set_ylim(-span, span)
    zlow = min(-(robot.upper_arm + robot.forearm), float(pj[:, 2].min()) - 0.05) * mm
    ax.set_zlim(zlow, 0.15 * span)
    ax.set_box_aspect((2 * span, 2 * span, 0.15 * span - zlow))
    for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
        axis.set_major_locator(MaxNLocator(4))
    if title is not None:
        ax.set_title(title)
    return ax


def draw_robot_side(
    robot: DeltaRobot,
    theta: ArrayLike,
    direction: ArrayLike,
    *,
    ax: Axes | None = None,
    labels: bool = True,
    horizontal_label: str = "horizontal",
    title: str | None = None,
) -> Axes:
    """Draw the robot as seen from the side, along a horizontal direction, in 2-D.

    An orthographic view: each point is drawn at ``(e_h . x, z)`` with
    ``e_h = e_z x d / |e_z x d|``, the horizontal axis of the picture, for the viewing
    direction ``d`` (only its horizontal part counts). Unlike a 3-D axes turned to the
    same view (:func:`draw_robot`), the picture is flat: tick labels sit on the frame
    and both axes are to scale, which is what the edge-on views of a singular pose
    need.

    Parameters
    ----------
    robot : DeltaRobot
        The robot.
    theta : array_like, shape (3,)
        Joint angles in rad (any pose that :func:`~deltalib.kinematics.fk` solves,
        joint limits not checked).
    direction : array_like, shape (3,)
        The viewing direction; e.g. ``(1, 0, 0)`` looks along x and shows y
        horizontally.
    ax : matplotlib Axes, optional
        A 2-D axes to draw on; a new figure is made if None.
    labels : bool, default True
        Label the axes (in mm) and the arms.
    horizontal_label : str, default "horizontal"
        The name of the horizontal axis (``"y"`` for a view along x), shown with "[mm]".
    title : str, optional
        Axes title.

    Returns
    -------
    matplotlib.axes.Axes

    Raises
    ------
    ValueError
        If ``direction`` is vertical (it has no horizontal part) or the pose has no
        platform position.
    """
    d = np.asarray(direction, dtype=float).reshape(3).copy()
    d[2] = 0.0
    if not np.isfinite(d).all() or np.linalg.norm(d) < 1e-12:
        raise ValueError(f"draw_robot_side: direction must have a horizontal part, got "
                         f"{direction!r}")
    e_h = np.cross([0.0, 0.0, 1.0], d / np.linalg.norm(d))
    theta = np.asarray(theta, dtype=float)
    pos = fk(robot, theta)
    if ax is None:
        _, ax = plt.subplots(figsize=(5, 5))
    mm = 1e3

    def view(points: NDArray) -> tuple[NDArray, NDArray]:
        pts = np.atleast_2d(points) * mm
        return pts @ e_h, pts[:, 2]

    base = robot.base_joints
    elbows = elbow_positions(robot, theta)
    pj = platform_joints(robot, pos)
    ax.plot(*view(_triangle(base)), color="0.3", lw=2.5)
    for i in range(3):
        c = ARM_COLORS[i]
        ax.plot(*view(np.vstack([base[i], elbows[i]])), color=c, lw=4,
                solid_capstyle="round")
        ax.plot(*view(np.vstack([elbows[i], pj[i]])), color=c, lw=1.5)
        ax.plot(*view(base[i]), "o", color="k", ms=4)
        ax.plot(*view(elbows[i]), "o", color=c, ms=4.5)
    if labels:  # arms whose joints coincide in this view share one label, "2, 3"
        h_base = view(base)[0]
        done: set[int] = set()
        for i in range(3):
            if i in done:
                continue
            same = [j for j in range(3) if abs(h_base[j] - h_base[i]) < 2.0]
            done.update(same)
            ax.annotate(", ".join(str(j + 1) for j in same), (h_base[i], 0.0),
                        xytext=(0, 6), textcoords="offset points", ha="center",
                        color=ARM_COLORS[i] if len(same) == 1 else "0.2", fontsize=10,
                        fontweight="bold")
    ax.plot(*view(_triangle(pj)), color="k", lw=2)
    ax.plot(*view(pos), "x", color="crimson", ms=7, mew=2)
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, lw=0.5, alpha=0.5)
    if labels:
        ax.set_xlabel(f"{horizontal_label} [mm]")
        ax.set_ylabel("z [mm]")
    if title is not None:
        ax.set_title(title)
    return ax


def animate_robot(
    robot: DeltaRobot,
    t: ArrayLike,
    theta: ArrayLike,
    *,
    frames: int = 40,
    trace: bool = True,
    target: ArrayLike | None = None,
    title: str | None = None,
    interval_scale: float = 1.0,
):
    """Animate the robot along a joint trajectory (for notebooks and the HTML book).

    Returns a matplotlib ``FuncAnimation``; in a notebook show it with
    :func:`animation_html`, which embeds the frames in the page so that it plays in
    the static HTML without a kernel or network.

    Parameters
    ----------
    robot : DeltaRobot
        The robot.
    t : array_like, shape (n,)
        Times in s.
    theta : array_like, shape (n, 3)
        Joint angles in rad at those times.
    frames : int, default 40
        Number of frames (samples of the trajectory, evenly spaced in time).
    trace : bool, default True
        Draw the path travelled by the platform so far.
    target : array_like, shape (m, 3), optional
        A desired platform path in m, drawn dashed.
    title : str, optional
        Title; the current time is appended.
    interval_scale : float, default 1.0
        Playback speed: 1 plays in real time, 2 twice as slowly.

    Returns
    -------
    matplotlib.animation.FuncAnimation
        The animation (its figure is closed, so it is not also shown as a still).
    """
    from matplotlib.animation import FuncAnimation

    ts = np.asarray(t, dtype=float)
    th = np.asarray(theta, dtype=float)
    if ts.ndim != 1 or th.shape != (len(ts), 3):
        raise ValueError(f"t must have shape (n,) and theta (n, 3), got {ts.shape}, {th.shape}")
    if frames < 2:
        raise ValueError("frames must be at least 2")
    idx = np.unique(np.linspace(0, len(ts) - 1, frames).round().astype(int))
    pos = fk(robot, th) * 1e3
    fig = plt.figure(figsize=(5.5, 5), dpi=72)
    ax = fig.add_subplot(projection="3d")
    label = title or robot.name

    def update(j: int):
        k = idx[j]
        ax.cla()
        draw_robot(robot, th[k], ax=ax, title=f"{label}   t = {ts[k]:.2f} s")
        if target is not None:
            tg = np.asarray(target, dtype=float) * 1e3
            ax.plot(tg[:, 0], tg[:, 1], tg[:, 2], "k--", lw=1)
        if trace:
            ax.plot(pos[: k + 1, 0], pos[: k + 1, 1], pos[: k + 1, 2], color="crimson", lw=1.5)
        return []

    dt = float(np.median(np.diff(ts[idx]))) if len(idx) > 1 else 0.1
    anim = FuncAnimation(fig, update, frames=len(idx), interval=1e3 * dt * interval_scale,
                         blit=False)
    plt.close(fig)
    return anim


def pose_message(robot: DeltaRobot, p: ArrayLike) -> tuple[str, NDArray[np.float64] | None]:
    """Say in plain words which joint angles put the platform at ``p``, or why none do.

    Parameters
    ----------
    robot : DeltaRobot
        The robot.
    p : array_like, shape (3,)
        Platform centre in m.

    Returns
    -------
    message : str
        ``"theta = (..., ..., ...) deg"`` with the position in mm, or, when
        :func:`~deltalib.kinematics.ik` raises
        :class:`~deltalib.kinematics.UnreachableError`, a sentence saying that the
        position is out of reach, followed by the error's reason (which arm, by how
        much).
    theta : ndarray, shape (3,), or None
        The joint angles in rad, or None when the position is out of reach.
    """
    pos = np.asarray(p, dtype=float)
    where = "(" + ", ".join(f"{1e3 * c:.0f}" for c in pos) + ") mm"
    try:
        theta = ik(robot, pos)
    except UnreachableError as exc:
        # the advice about check_limits is for code, not for someone moving a slider
        reason = str(exc).split(" (pass check_limits")[0]
        return (f"The platform cannot be at (x, y, z) = {where}: {reason}. "
                "Move a slider back towards the middle of its range."), None
    angles = ", ".join(f"{a:.1f}" for a in np.degrees(theta))
    return f"At (x, y, z) = {where} the joint angles are theta = ({angles}) deg.", theta


def pose_explorer(robot: DeltaRobot, *, n_samples: int = 1000):
    """Sliders for the platform position that redraw the robot (Jupyter only).

    Three sliders set the platform centre x, y, z in mm, over the range of the
    positions of :func:`~deltalib.kinematics.sample_workspace`; each change solves
    the inverse kinematics, redraws the robot with :func:`draw_robot` and shows the
    joint angles in deg, or, out of reach, a plain message
    (:func:`pose_message`). Widgets need a running kernel: the HTML book shows a
    static figure instead.

    Parameters
    ----------
    robot : DeltaRobot
        The robot.
    n_samples : int, default 1000
        Number of workspace samples used to choose the slider ranges.

    Returns
    -------
    ipywidgets.VBox
        The explorer, to display in a notebook. Its attributes ``sliders`` (a dict
        of the ``x``, ``y``, ``z`` ``FloatSlider`` widgets, in mm), ``status`` (the
        ``HTML`` widget holding the message) and ``output`` (the ``Output`` widget
        holding the figure) let code drive it.

    Examples
    --------
    >>> from deltalib import DeltaRobot
    >>> explorer = pose_explorer(DeltaRobot())     # doctest: +SKIP
    >>> explorer.sliders["z"].value -= 50          # doctest: +SKIP
    """
    import html

    import ipywidgets as widgets
    from IPython.display import display

    pts, _ = sample_workspace(robot, n_samples, seed=0)
    mm = 1e3 * pts
    lo, hi = np.floor(mm.min(axis=0)), np.ceil(mm.max(axis=0))
    start = (0.0, 0.0, float(np.round(np.median(mm[:, 2]))))
    sliders = {
        name: widgets.FloatSlider(value=start[k], min=float(lo[k]), max=float(hi[k]), step=1.0,
                                  description=f"{name} [mm]", continuous_update=False,
                                  readout_format=".0f")
        for k, name in enumerate("xyz")
    }
    status = widgets.HTML()
    output = widgets.Output()

    def redraw(_change: Any = None) -> None:
        p = np.array([sliders[c].value for c in "xyz"]) / 1e3
        message, theta = pose_message(robot, p)
        status.value = f"<p>{html.escape(message)}</p>"
        if theta is None:
            # no robot to draw: remove the previous pose's figure at once (a
            # clear_output(wait=True) would keep it until the next figure arrives)
            output.clear_output()
            return
        with output:
            output.clear_output(wait=True)
            fig = plt.figure(figsize=(5, 4.5))
            ax = fig.add_subplot(projection="3d")
            angles = ", ".join(f"{a:.1f}" for a in np.degrees(theta))
            draw_robot(robot, theta, ax=ax, title=f"theta = ({angles}) deg")
            display(fig)
            plt.close(fig)

    for slider in sliders.values():
        slider.observe(redraw, names="value")
    box = widgets.VBox([widgets.HBox(list(sliders.values())), status, output])
    box.sliders, box.status, box.output = sliders, status, output
    redraw()
    return box


def animation_html(anim: Any, *, default_mode: str = "loop") -> Any:
    """Embed an animation in a notebook so that it plays offline, in Jupyter and in the HTML book.

    ``anim.to_jshtml()`` embeds every frame as an image and adds play buttons, but it
    also links a FontAwesome style sheet from a CDN, which an offline book must not
    load. This returns the same HTML without that link (the buttons keep working; the
    book's theme ships its own icons), made robust for JupyterLab:

    - the picture holds the first frame and its size in the HTML itself, so it shows
      after "Run All" even in a cell that JupyterLab has not laid out yet (its default
      windowing mode skips the layout of cells outside the view, and an empty
      ``<img>`` filled in by script there stays 0 x 0 until the cell is clicked);
    - the player is created as soon as its elements are in the page (retried until
      then), so the first click on a button already plays.

    Parameters
    ----------
    anim : matplotlib.animation.Animation
        For example the result of :func:`animate_robot`.
    default_mode : {"loop", "once", "reflect"}, default "loop"
        What the player does at the last frame.

    Returns
    -------
    IPython.display.HTML
        Display it as the last expression of a cell.
    """
    import re

    from IPython.display import HTML

    html = anim.to_jshtml(default_mode=default_mode)
    html = re.sub(r"<link[^>]*font-awesome[^>]*>", "", html)
    first = re.search(r'frames\[0\] = "(data:image/png;base64,[^"]*)"', html)
    if first is not None:
        data = first.group(1).replace("\\\n", "")
        width, height = _png_size(data)
        html = re.sub(
            r'<img id="(_anim_img\w+)">',
            lambda m: (f'<img id="{m.group(1)}" src="{data}" width="{width}" '
                       f'height="{height}" style="width: {width}px; height: {height}px;" '
                       'alt="animation">'),
            html, count=1)
    # create the player once its elements are in the page, not once after 0 ms
    html = re.sub(
        r"setTimeout\(function\(\) \{\s*(anim\w+) = new Animation\(frames, img_id, slider_id, "
        r"(\S+),\s*loop_select_id\);\s*\}, 0\);",
        lambda m: ("var tries = 0;\n    var start = function() {\n"
                   "      if (!document.getElementById(slider_id)) {\n"
                   "        if (++tries < 1200) { setTimeout(start, 50); }\n"
                   "        return;\n      }\n"
                   f"      {m.group(1)} = new Animation(frames, img_id, slider_id, {m.group(2)}, "
                   "loop_select_id);\n    };\n    setTimeout(start, 0);"),
        html, count=1)
    return HTML(html)


def _png_size(data_uri: str) -> tuple[int, int]:
    """Width and height in pixels of a PNG given as a base64 ``data:`` URI."""
    import base64
    import struct

    head = base64.b64decode(data_uri.split(",", 1)[1][:64])
    width, height = struct.unpack(">II", head[16:24])
    return int(width), int(height)
