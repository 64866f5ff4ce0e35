"""Pictures of the pybullet world: the scene from above, and the robot's camera view.

:func:`snapshot` draws, with matplotlib, the walls, the door posts, the door at its
angle, the path the robot drove (truly and as it believed), the finder's door-post
map (B.2) when it surveyed, the robot where it truly is and where it believes it is
with its 2-sigma uncertainty ellipse, the sonar cones with their ranges, and the
points the line striper lights, under a title of what happened, with every mark in
the legend.  :func:`camera_image` renders what the line striper's camera sees with
pybullet's TinyRenderer, which needs no screen: the door, its posts and the wall, lit
and shaded, with the stripe's hits, the door leaf as the beta estimator reads it and
beta as read drawn onto the image.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from .quiet_pybullet import pb

from .modules.finder import CELL, DoorPostMap
from .sensors import LineStriper, SonarRing
from .world import World


def snapshot(world: World, path: str | Path, ring: SonarRing = SonarRing(),
             striper: LineStriper = LineStriper(), door_map: DoorPostMap | None = None,
             title: str | None = None) -> None:
    """The scene from above as PNG (:func:`scene_figure`)."""
    scene_figure(world, ring, striper, door_map, title).savefig(path, dpi=110)


def scene_title(beta: float, uncertainty: float, actions: list[str], actuator_action: str, ended: str) -> str:
    """What happened, for a scene's title: the door's angle, the uncertainty, the sequence and the outcome.

    >>> print(scene_title(30.0, 0.05, ["pinger", "beta_est"], "abort", "aborted"))
    beta = 30 deg, positional uncertainty 0.05 m
    pinger -> beta_est -> abort; ended in aborted
    """
    return (f"beta = {beta:g} deg, positional uncertainty {uncertainty:g} m\n"
            f"{' -> '.join([*actions, actuator_action])}; ended in {ended}")


def title_scene(fig, title: str) -> None:
    """Put ``title`` (:func:`scene_title`) over a :func:`scene_figure`, which may be drawn before it is known."""
    fig.axes[0].set_title(title, fontsize=8.5, loc="left")
    fig.tight_layout()


#: Metres of the scene around everything drawn (the wall, the door, the path, the robot).
MARGIN = 0.4


def scene_figure(world: World, ring: SonarRing = SonarRing(), striper: LineStriper = LineStriper(),
                 door_map: DoorPostMap | None = None, title: str | None = None):
    """The scene from above, with ``door_map`` (the finder's, B.2) when given, and ``title`` (what happened)
    over it: every mark in the legend, and a frame that holds the wall, the door, the whole path and the
    robot (truly and as it believes)."""
    from matplotlib.figure import Figure
    from matplotlib.patches import Ellipse, Polygon, Rectangle, Wedge

    d = world.doorway
    fig = Figure(figsize=(9.5, 6))
    ax = fig.add_subplot()
    ax.set_aspect("equal")
    if door_map is not None and door_map.counts.any():
        low = door_map.low - CELL / 2
        high = low + np.array(door_map.shape) * CELL
        ax.imshow(door_map.counts.T, origin="lower", extent=(low[0], high[0], low[1], high[1]), cmap="Purples",
                  alpha=0.8, interpolation="nearest", zorder=0)
        ax.plot([], [], color="indigo", linewidth=6, alpha=0.5, label="door-post map (finder, B.2)")
    if world.trail:
        truth = np.array([p for p, _ in world.trail])
        believed = np.array([b for _, b in world.trail])
        ax.plot(truth[:, 0], truth[:, 1], color="tab:orange", linewidth=1.2, label="path (truth)")
        ax.plot(believed[:, 0], believed[:, 1], color="tab:red", linewidth=0.9, linestyle=":", label="path (belief)")
    side = d.wall_length / 2
    post_x = d.width / 2 + d.post_width
    for s in (-1, 1):
        x0 = post_x if s > 0 else -side
        ax.add_patch(Rectangle((x0, -d.wall_thickness / 2), side - post_x, d.wall_thickness, color="0.55"))
        ax.add_patch(Rectangle((s * d.width / 2 if s > 0 else -post_x, -d.post_depth / 2), d.post_width,
                               d.post_depth, color="0.3"))
    hinge = np.array([-d.width / 2, d.post_depth / 2 - d.door_thickness / 2])
    tip = hinge + d.width * np.array([math.cos(math.radians(world.beta)), math.sin(math.radians(world.beta))])
    ax.plot(*zip(hinge, tip), color="saddlebrown", linewidth=4, label=f"door, beta = {world.beta:g} deg")

    def robot(pose, **style):
        x, y, th = pose
        c, s = math.cos(th), math.sin(th)
        hl, hw = world.robot.length / 2, world.robot.width / 2
        corners = [(x + c * a - s * b, y + s * a + c * b) for a, b in ((hl, hw), (-hl, hw), (-hl, -hw), (hl, -hw))]
        ax.add_patch(Polygon(corners, closed=True, **style))
        ax.arrow(x, y, 0.3 * c, 0.3 * s, head_width=0.05, color=style.get("edgecolor", "k"))

    ranges = ring.scan(world)
    x, y, th = world.pose
    for k, (a, r) in enumerate(zip(ring.angles(), ranges)):
        heading = math.degrees(th + a)
        origin = (x + world.robot.length / 2 * math.cos(th + a), y + world.robot.length / 2 * math.sin(th + a))
        ax.add_patch(Wedge(origin, r, heading - ring.opening_deg / 2, heading + ring.opening_deg / 2,
                           alpha=0.08 if r >= ring.max_range else 0.2, color="tab:blue",
                           label="sonar cones to their echoes (faint: none)" if k == 0 else None))
    robot(world.pose, facecolor="tab:orange", edgecolor="k", alpha=0.8, label="robot (truth)")
    robot(world.belief.mean, fill=False, edgecolor="tab:red", linestyle="--", label="robot (belief)")
    values, vectors = np.linalg.eigh(world.belief.cov[:2, :2])
    angle = math.degrees(math.atan2(vectors[1, -1], vectors[0, -1]))
    ax.add_patch(Ellipse(tuple(world.belief.mean[:2]), 4 * math.sqrt(max(values[-1], 0)),
                         4 * math.sqrt(max(values[0], 0)), angle=angle, fill=False, edgecolor="tab:red",
                         label="2-sigma uncertainty"))
    lit = [p for p in striper.lit_points(world) if len(p)]
    if lit:
        points = np.vstack(lit)
        ax.scatter(points[:, 0], points[:, 1], s=2, color="tab:green", label="stripe hits (line striper)")
    if world.trail:
        start = world.trail[0][0]
        ax.scatter([start[0]], [start[1]], marker="o", s=30, color="tab:orange", edgecolors="k", zorder=3,
                   label="start (truth)")
    # The frame: the default view, grown to hold the path, the robot and the door.
    drawn = [np.array([-2.0, -2.5]), np.array([2.0, 1.5]), tip, np.asarray(world.pose[:2]),
             np.asarray(world.belief.mean[:2])] + [np.asarray(p[:2]) for pair in world.trail for p in pair]
    low, high = np.min(drawn, axis=0) - MARGIN, np.max(drawn, axis=0) + MARGIN
    ax.set_xlim(low[0], high[0])
    ax.set_ylim(low[1], high[1])
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m] (room A below the wall, room B above)")
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=7, borderaxespad=0.0)
    if title:
        title_scene(fig, title)
    else:
        fig.tight_layout()
    return fig


def project(points: np.ndarray, view: list[float], projection: list[float], width: int,
            height: int) -> np.ndarray:
    """World points (k, 3) to pixel coordinates (k, 2) of an image rendered with ``view`` and ``projection``.

    pybullet's matrices are column-major OpenGL ones: clip = P V p, then the
    perspective division, then the viewport (rows counted from the top).
    """
    v = np.asarray(view, dtype=float).reshape(4, 4).T
    p = np.asarray(projection, dtype=float).reshape(4, 4).T
    clip = (p @ v @ np.hstack([points, np.ones((len(points), 1))]).T).T
    ndc = clip[:, :3] / clip[:, 3:4]
    return np.column_stack([(ndc[:, 0] + 1) / 2 * width, (1 - ndc[:, 1]) / 2 * height])


def camera_image(world: World, path: str | Path, striper: LineStriper = LineStriper(),
                 width: int = 320, height: int = 240) -> None:
    """What the line striper's camera sees as PNG (:func:`camera_figure`)."""
    camera_figure(world, striper, width, height).savefig(path, dpi=100)


def leaf_as_read(world: World, striper: LineStriper = LineStriper()):
    """The beta estimator's reading (C.3) of what the camera sees now, from the robot's believed pose: the
    door-leaf segment it takes (its two ends on the floor plan) and beta, or None when it reads nothing."""
    from .modules.beta_estimator import COLUMN_BIN, centre_stripe, in_door_sweep, regions, segment_beta

    image = striper.image(world)
    if not any(len(p) for p in image):
        return None
    pixels = np.vstack([p for p in image if len(p)])
    column = striper.column_spacing if striper.fan_deg is not None else COLUMN_BIN
    found = [segment_beta(r, striper, world.belief.mean) for r in regions(centre_stripe(pixels, column))]
    found = [s for s in found if in_door_sweep(s, world.doorway)]
    return max(found, key=lambda s: s.columns) if found else None


def camera_figure(world: World, striper: LineStriper = LineStriper(), width: int = 320, height: int = 240):
    """What the line striper's camera sees, rendered headless by TinyRenderer and annotated: the stripe's
    hits, the door leaf as the beta estimator reads it (C.3) and beta as read beside the true beta."""
    from matplotlib.figure import Figure

    origin, axes = striper.camera_frame(world.pose)
    target = origin + axes[2]
    view = pb.computeViewMatrix(origin.tolist(), target.tolist(), axes[0].tolist(), physicsClientId=world.client)
    fov = math.degrees(2 * math.atan(striper.rows / 2 / striper.focal))
    projection = pb.computeProjectionMatrixFOV(fov, width / height, 0.05, 20.0, physicsClientId=world.client)
    _, _, rgba, _, _ = pb.getCameraImage(width, height, view, projection, renderer=pb.ER_TINY_RENDERER,
                                         lightDirection=[1.0, -2.0, 3.0], shadow=1, lightAmbientCoeff=0.5,
                                         lightDiffuseCoeff=0.6, physicsClientId=world.client)
    image = np.reshape(np.asarray(rgba, dtype=np.uint8), (height, width, 4))
    fig = Figure(figsize=(width / 100 * 1.6, height / 100 * 1.6 + 0.5), dpi=100)
    ax = fig.add_axes((0.0, 0.0, 1.0, (height / 100 * 1.6) / (height / 100 * 1.6 + 0.5)))
    ax.imshow(image)
    lit = [p for p in striper.lit_points(world) if len(p)]
    if lit:
        points = np.vstack(lit)
        pixels = project(points, view, projection, width, height)
        ax.scatter(pixels[:, 0], pixels[:, 1], s=3, color="lime", edgecolors="none",
                   label="stripe hits (three light planes)")
        leaf = leaf_as_read(world, striper)
        if leaf is not None:
            level = float(np.median(points[:, 2]))
            ends = project(np.array([[*leaf.ends_world[0], level], [*leaf.ends_world[1], level]]), view, projection,
                           width, height)
            ax.plot(ends[:, 0], ends[:, 1], color="magenta", linewidth=2.5, label="door leaf as read (C.3)")
    else:
        leaf = None
    read = f"beta as read {leaf.beta:.0f} deg" if leaf is not None else "no leaf read"
    fig.text(0.01, 0.99, f"line striper's camera: {read} (true beta {world.beta:g} deg)", fontsize=9,
             va="top", ha="left")
    ax.set_xlim(0, width)
    ax.set_ylim(height, 0)
    ax.set_axis_off()
    if lit:
        ax.legend(loc="lower right", fontsize=7)
    return fig
