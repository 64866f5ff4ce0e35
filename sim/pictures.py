"""Pictures of the pybullet world: the scene from above, and the robot's camera view.

:func:`snapshot` draws, with matplotlib, the walls, the door posts, the door at its
angle, the robot where it truly is and where it believes it is with its 2-sigma
uncertainty ellipse, the sonar cones with their ranges, and the points the line
striper lights.  :func:`camera_image` renders what the robot's camera sees with
pybullet's TinyRenderer, which needs no screen.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pybullet as pb

from .sensors import LineStriper, SonarRing
from .world import World


def snapshot(world: World, path: str | Path, ring: SonarRing = SonarRing(),
             striper: LineStriper = LineStriper()) -> None:
    """The scene from above as PNG."""
    from matplotlib.figure import Figure
    from matplotlib.patches import Ellipse, Polygon, Rectangle, Wedge

    d = world.doorway
    fig = Figure(figsize=(7, 6))
    ax = fig.add_subplot()
    ax.set_aspect("equal")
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
    for a, r in zip(ring.angles(), ranges):
        heading = math.degrees(th + a)
        origin = (x + world.robot.length / 2 * math.cos(th + a), y + world.robot.length / 2 * math.sin(th + a))
        ax.add_patch(Wedge(origin, r, heading - ring.opening_deg / 2, heading + ring.opening_deg / 2,
                           alpha=0.08 if r >= ring.max_range else 0.2, color="tab:blue"))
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
        ax.scatter(points[:, 0], points[:, 1], s=2, color="tab:green", label="stripe hits")
    ax.set_xlim(-2.0, 2.0)
    ax.set_ylim(-2.5, 1.5)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m] (room A below the wall, room B above)")
    ax.legend(loc="upper right", fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def camera_image(world: World, path: str | Path, striper: LineStriper = LineStriper(),
                 width: int = 320, height: int = 240) -> None:
    """What the robot's camera sees, rendered headless by TinyRenderer, as PNG."""
    from matplotlib.figure import Figure

    origin, axes = striper.camera_frame(world.pose)
    target = origin + axes[2]
    view = pb.computeViewMatrix(origin.tolist(), target.tolist(), axes[0].tolist(), physicsClientId=world.client)
    fov = math.degrees(2 * math.atan(striper.rows / 2 / striper.focal))
    projection = pb.computeProjectionMatrixFOV(fov, width / height, 0.05, 20.0, physicsClientId=world.client)
    _, _, rgba, _, _ = pb.getCameraImage(width, height, view, projection, renderer=pb.ER_TINY_RENDERER,
                                         physicsClientId=world.client)
    image = np.reshape(np.asarray(rgba, dtype=np.uint8), (height, width, 4))
    fig = Figure(figsize=(width / 100, height / 100), dpi=100)
    ax = fig.add_axes((0.0, 0.0, 1.0, 1.0))
    ax.imshow(image)
    ax.set_axis_off()
    fig.savefig(path, dpi=100)
