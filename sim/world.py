"""The pybullet world: a doorway with a hinged door, and a Labmate-sized robot (appendix B-D).

pybullet runs headless (``DIRECT``) unless a window is asked for.  The scene: a
floor; a wall along the x axis at y = 0 with a doorway of known width between two
door posts that stand proud of the wall on both sides (the corner reflectors of
B.3); a door hinged on the left post (x = -width/2) on a revolute joint, at angle
beta from the doorway's plane, opening into room B (y > 0); and a box robot.

The robot's truth (its pybullet pose) is kept apart from its belief (a pose
estimate and covariance, grown by odometry noise as it drives): modules read the
belief and their sensors, never the true pose.  Driving follows set-points (B.4):
turn to face the next point, drive straight to it, turn to its heading; the path is
checked against the obstacles at every step and the motion stops where it would
collide.
"""

from __future__ import annotations

import math
import signal
import threading
from dataclasses import dataclass, field

import numpy as np
from .quiet_pybullet import pb

from .facts import DOOR_WIDTH


#: The uncertainty the planner sees is this many standard deviations of the pose belief.
UNCERTAINTY_SIGMAS = 2.0


def reported_uncertainty(sigma: float) -> float:
    """An uncertainty as the state variables give it: ``UNCERTAINTY_SIGMAS`` standard deviations ``sigma``.

    The one convention of the sim: the world's ``uncertainty`` and every module's reported change
    use it (C.5: the uncertainty bounds the error).

    >>> reported_uncertainty(0.04)
    0.08
    """
    return UNCERTAINTY_SIGMAS * sigma
#: Where the robot arrives at the door, facing it (the pinger's place, D.2), and the
#: heading uncertainty it arrives with (one standard deviation).
ARRIVAL = (0.0, -0.7, math.pi / 2)
HEADING_SIGMA = math.radians(1.0)


def _keep_interrupts() -> None:
    """Give SIGINT back to Python: connecting pybullet installs a C handler that swallows Ctrl-C."""
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, signal.getsignal(signal.SIGINT))


@dataclass(frozen=True)
class DoorwaySpec:
    """The doorway's dimensions in metres: the robot's a-priori map of it."""

    width: float = DOOR_WIDTH     # between the door posts (B.2: known "exactly")
    wall_thickness: float = 0.10
    wall_length: float = 8.0
    wall_height: float = 2.0
    post_width: float = 0.08
    post_depth: float = 0.20      # posts stand proud of the wall on both sides
    door_thickness: float = 0.04


@dataclass(frozen=True)
class RobotSpec:
    """A TRC Labmate base (about 76 cm square) with its sensor mast."""

    length: float = 0.76
    width: float = 0.76
    height: float = 0.50
    #: Odometry noise: standard deviation of the distance error per metre driven,
    #: of the heading error per metre driven (rad/m) and per radian turned.
    distance_noise: float = 0.01
    heading_noise_per_metre: float = 0.005
    heading_noise_per_radian: float = 0.01


@dataclass
class PoseBelief:
    """The robot's estimate of its pose (x, y, theta) and the covariance of that estimate."""

    mean: np.ndarray
    cov: np.ndarray

    @property
    def uncertainty(self) -> float:
        """The positional uncertainty in metres: the 1-sigma radius along the worst direction."""
        return float(math.sqrt(max(np.linalg.eigvalsh(self.cov[:2, :2]).max(), 0.0)))

    @property
    def heading_uncertainty(self) -> float:
        return float(math.sqrt(max(self.cov[2, 2], 0.0)))


@dataclass(frozen=True)
class SetPoint:
    """A point to drive to (B.4), and the heading to face there (radians), forwards or backwards."""

    x: float
    y: float
    heading: float
    forwards: bool = True


#: The scene's colours, as the camera sees them: wall, door posts, door, floor and robot.
COLOURS = {"wall": [0.78, 0.78, 0.72, 1.0], "post": [0.35, 0.38, 0.45, 1.0], "door": [0.60, 0.38, 0.20, 1.0],
           "floor": [0.55, 0.60, 0.50, 1.0], "robot": [0.85, 0.55, 0.20, 1.0]}


#: This process's one DIRECT connection for shared scenes (a study's worker), made on first use.
_CONNECTION: list[int] = []


def _process_connection() -> int:
    """The process's pybullet DIRECT connection, connected again if it was lost."""
    if not _CONNECTION or not pb.isConnected(_CONNECTION[0]):
        _CONNECTION[:] = [pb.connect(pb.DIRECT)]
    return _CONNECTION[0]


def _quaternion(theta: float) -> list[float]:
    return [0.0, 0.0, math.sin(theta / 2), math.cos(theta / 2)]


@dataclass
class World:
    """The pybullet scene, the robot's true pose and its belief.

    Implements :class:`~sensorplan.sim.worlds.DoorScene`; its modules see it
    through a :class:`~sensorplan.sim.robot.Robot`.
    """

    beta: float                                  # degrees
    start: tuple[float, float, float] = (0.0, -1.5, math.pi / 2)
    start_cov: np.ndarray | None = None
    seed: int = 0
    doorway: DoorwaySpec = DoorwaySpec()
    robot: RobotSpec = RobotSpec()
    gui: bool = False
    #: Build the scene on the process's one DIRECT connection (kept open) instead of a new one.
    shared: bool = False
    #: How well the doorway is lit, from 0 (dark) to 1 (the lab's lights): what a camera's image gets.
    lighting: float = 1.0
    step: float = 0.05                           # metres per motion step
    client: int = field(init=False)
    pending_fix: tuple | None = field(init=False, default=None)
    #: Every pose the robot drove through: (true pose, believed pose), for pictures.
    trail: list[tuple[np.ndarray, np.ndarray]] = field(init=False, default_factory=list)

    def __post_init__(self) -> None:
        self.rng = np.random.default_rng(self.seed)
        if self.shared and not self.gui:
            self.client = _process_connection()
            pb.resetSimulation(physicsClientId=self.client)
        else:
            self.client = pb.connect(pb.GUI if self.gui else pb.DIRECT)
        _keep_interrupts()
        self._build()
        cov = np.zeros((3, 3)) if self.start_cov is None else np.asarray(self.start_cov, dtype=float)
        believed = np.array(self.start, dtype=float)
        error = self.rng.multivariate_normal(np.zeros(3), cov) if cov.any() else np.zeros(3)
        self.pose = believed + error               # the truth, drawn from the start covariance
        self.belief = PoseBelief(believed, cov.copy())
        self._place_robot()

    # -- the scene -------------------------------------------------------------------
    def _box(self, half: list[float], position: list[float], colour: str, theta: float = 0.0,
             mass: float = 0.0) -> int:
        shape = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=half, physicsClientId=self.client)
        visual = pb.createVisualShape(pb.GEOM_BOX, halfExtents=half, rgbaColor=COLOURS[colour],
                                      physicsClientId=self.client)
        return pb.createMultiBody(mass, shape, visual, basePosition=position, baseOrientation=_quaternion(theta),
                                  physicsClientId=self.client)

    def _build(self) -> None:
        d = self.doorway
        h = d.wall_height / 2
        self.floor = self._box([d.wall_length, d.wall_length, 0.01], [0, 0, -0.01], "floor")
        side = (d.wall_length / 2 - d.width / 2 - d.post_width) / 2
        offset = d.width / 2 + d.post_width + side
        self.walls = [self._box([side, d.wall_thickness / 2, h], [s * offset, 0, h], "wall") for s in (-1, 1)]
        px = d.width / 2 + d.post_width / 2
        self.posts = [self._box([d.post_width / 2, d.post_depth / 2, h], [s * px, 0, h], "post") for s in (-1, 1)]
        hinge = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=[0.01, 0.01, h], physicsClientId=self.client)
        length = d.width - 0.01
        panel = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=[length / 2, d.door_thickness / 2, h * 0.98],
                                        collisionFramePosition=[length / 2, 0, 0], physicsClientId=self.client)
        look = pb.createVisualShape(pb.GEOM_BOX, halfExtents=[length / 2, d.door_thickness / 2, h * 0.98],
                                    visualFramePosition=[length / 2, 0, 0], rgbaColor=COLOURS["door"],
                                    physicsClientId=self.client)
        self.door = pb.createMultiBody(
            0, hinge, basePosition=[-d.width / 2, d.post_depth / 2 - d.door_thickness / 2, h],
            linkMasses=[0.0], linkCollisionShapeIndices=[panel], linkVisualShapeIndices=[look],
            linkPositions=[[0, 0, 0]], linkOrientations=[[0, 0, 0, 1]], linkInertialFramePositions=[[0, 0, 0]],
            linkInertialFrameOrientations=[[0, 0, 0, 1]], linkParentIndices=[0],
            linkJointTypes=[pb.JOINT_REVOLUTE], linkJointAxis=[[0, 0, 1]], physicsClientId=self.client)
        self.set_door(self.beta)
        r = self.robot
        self.body = self._box([r.length / 2, r.width / 2, r.height / 2], [0, 0, r.height / 2 + 0.01], "robot")
        self.obstacles = [*self.walls, *self.posts, self.door]

    def corners(self) -> np.ndarray:
        """The vertical edges of the door posts (x, y): where sound comes back from any side."""
        d = self.doorway
        out = []
        for s in (-1, 1):
            cx = s * (d.width / 2 + d.post_width / 2)
            for ex in (-d.post_width / 2, d.post_width / 2):
                for ey in (-d.post_depth / 2, d.post_depth / 2):
                    out.append((cx + ex, ey))
        return np.array(out)

    def set_door(self, beta: float) -> None:
        """Swing the door to ``beta`` degrees (0: closed in the doorway's plane; 90: wide open)."""
        self.beta = float(beta)
        pb.resetJointState(self.door, 0, math.radians(self.beta), physicsClientId=self.client)

    def _place_robot(self, pose: np.ndarray | None = None) -> None:
        x, y, theta = self.pose if pose is None else pose
        pb.resetBasePositionAndOrientation(self.body, [x, y, self.robot.height / 2 + 0.01], _quaternion(theta),
                                           physicsClientId=self.client)

    def collides(self, pose: np.ndarray, margin: float = 0.02) -> bool:
        """Would the robot at ``pose`` touch an obstacle (the path check of B.4)?"""
        self._place_robot(pose)
        hit = any(pb.getClosestPoints(self.body, o, margin, physicsClientId=self.client) for o in self.obstacles)
        self._place_robot()
        return hit

    # -- motion with odometry ---------------------------------------------------------
    def _move(self, distance: float, turn: float) -> bool:
        """One odometry step: the truth moves with noise, the belief with the command."""
        r = self.robot
        noise_d = self.rng.normal(0, r.distance_noise * math.sqrt(abs(distance))) if distance else 0.0
        sigma_t = math.sqrt((r.heading_noise_per_metre ** 2) * abs(distance) + (r.heading_noise_per_radian ** 2) * abs(turn))
        noise_t = self.rng.normal(0, sigma_t) if sigma_t else 0.0
        x, y, th = self.pose
        true_d, true_t = distance + noise_d, turn + noise_t
        candidate = np.array([x + true_d * math.cos(th + true_t / 2), y + true_d * math.sin(th + true_t / 2),
                              th + true_t])
        if distance and self.collides(candidate):
            return False
        self.pose = candidate
        self._place_robot()
        self.trail.append((candidate.copy(), self.belief.mean.copy()))
        bx, by, bth = self.belief.mean
        mid = bth + turn / 2
        self.belief.mean = np.array([bx + distance * math.cos(mid), by + distance * math.sin(mid), bth + turn])
        jacobian = np.array([[1, 0, -distance * math.sin(mid)], [0, 1, distance * math.cos(mid)], [0, 0, 1]])
        g = np.array([[math.cos(mid), 0], [math.sin(mid), 0], [0, 1]])
        q = np.diag([(r.distance_noise ** 2) * abs(distance), sigma_t ** 2])
        self.belief.cov = jacobian @ self.belief.cov @ jacobian.T + g @ q @ g.T
        return True

    def turn_to(self, heading: float) -> None:
        delta = (heading - self.belief.mean[2] + math.pi) % (2 * math.pi) - math.pi
        steps = max(1, int(abs(delta) / math.radians(10)))
        for _ in range(steps):
            self._move(0.0, delta / steps)

    def drive(self, distance: float) -> float:
        """Drive straight (negative: backwards); return the distance covered before any obstacle."""
        done = 0.0
        n = max(1, int(abs(distance) / self.step + 0.5))
        for _ in range(n):
            if not self._move(distance / n, 0.0):
                break
            done += distance / n
        return done

    def follow(self, setpoints: list[SetPoint]) -> int:
        """Drive through ``setpoints`` as far as the path allows; return how many were reached."""
        reached = 0
        for sp in setpoints:
            bx, by, _ = self.belief.mean
            dx, dy = sp.x - bx, sp.y - by
            distance = math.hypot(dx, dy)
            if distance > 1e-6:
                face = math.atan2(dy, dx) + (0.0 if sp.forwards else math.pi)
                self.turn_to(face)
                if abs(self.drive(distance if sp.forwards else -distance)) < distance - 1e-6:
                    return reached
            self.turn_to(sp.heading)
            reached += 1
        return reached

    def fix(self, mean: np.ndarray, cov: np.ndarray) -> None:
        """A module's position fix replaces the belief (B.3's "update vehicle position")."""
        self.belief = PoseBelief(np.asarray(mean, dtype=float), np.asarray(cov, dtype=float))

    # -- what the planner sees (sensorplan.planner.control.World) ----------------------
    def variables(self) -> dict[str, float]:
        """The state variables: the positional uncertainty in metres, the heading's in degrees.

        As in C.5 the uncertainty bounds the error: each is reported as
        ``UNCERTAINTY_SIGMAS`` standard deviations of the belief (the position's
        along its worst axis).
        """
        return {"uncertainty": reported_uncertainty(self.belief.uncertainty),
                "heading_uncertainty": math.degrees(reported_uncertainty(self.belief.heading_uncertainty))}

    def apply(self, changes) -> None:
        """A report's changes arrive: a pending position fix takes effect with its report."""
        if "uncertainty" in changes and self.pending_fix is not None:
            self.fix(*self.pending_fix)
            self.pending_fix = None

    @classmethod
    def at_door(cls, beta: float, uncertainty: float, seed: int = 0, shared: bool = False) -> "World":
        """The robot arrived at the door with ``uncertainty`` metres, its true pose drawn from it.

        As in C.5 the uncertainty bounds the error: it is ``UNCERTAINTY_SIGMAS``
        standard deviations per axis.
        """
        axis = uncertainty / UNCERTAINTY_SIGMAS
        return cls(beta=beta, start=ARRIVAL, seed=seed,
                   start_cov=np.diag([axis ** 2, axis ** 2, HEADING_SIGMA ** 2]), shared=shared)

    def arrive(self, uncertainty: float) -> None:
        """The robot is at the door: it arrived with the start covariance, its true pose drawn from it."""

    def next_door(self, beta: float, uncertainty: float, lighting: float = 1.0) -> None:
        """A corridor's next door: the scene's door swung to ``beta`` degrees and lit by ``lighting``, and the
        robot arrived before it with ``uncertainty`` metres, its true pose drawn from that, as :meth:`at_door`
        draws it."""
        self.lighting = float(lighting)
        axis = uncertainty / UNCERTAINTY_SIGMAS
        cov = np.diag([axis ** 2, axis ** 2, HEADING_SIGMA ** 2])
        self.set_door(beta)
        self.pending_fix = None
        self.belief = PoseBelief(np.array(ARRIVAL, dtype=float), cov)
        self.pose = self.belief.mean + self.rng.multivariate_normal(np.zeros(3), cov)
        self._place_robot()

    def modules(self) -> list:
        """The three purposive modules of chapter 7, each with a view of the robot only."""
        from .modules.purposive import modules
        from .robot import Robot

        return modules(Robot(self))

    def position_error(self) -> float:
        """How far the true position is from the believed one, metres (for the experimenter)."""
        return float(np.hypot(*(self.pose[:2] - self.belief.mean[:2])))

    def close(self) -> None:
        if self.shared:
            return  # the process's connection stays for the next scene
        if self.client is not None and pb.isConnected(self.client):
            pb.disconnect(self.client)

    def __enter__(self) -> "World":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
