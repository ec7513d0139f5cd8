"""The robot's body: an omni-directional base with a torso (yaw), two Franka
Panda arms from `pybullet_data` and a pan-tilt head carrying the camera.

The base, torso and head are kinematic (poses set directly); the arms are
articulated and driven by position control.  Every call names the client id
of the world that owns the body: there is no global client.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import pybullet as p
import pybullet_data

from core.jobs import no_wait
from core.world import HANDS, Hand

ARM_JOINTS = tuple(range(7))
FINGER_JOINTS = (9, 10)
EE_LINK = 11  # panda_grasptarget, between the fingertips
MOUNT_Z = 0.55
MOUNT: dict[Hand, tuple[float, float]] = {"left": (-0.05, 0.24), "right": (-0.05, -0.24)}
#: The arms are mounted turned outwards: a Panda reaching straight along its
#: own base's x axis, hand level, is near a singularity (IK stalls in a
#: strip in front of each shoulder); turned, that strip leaves the table.
MOUNT_YAW: dict[Hand, float] = {"left": 0.6, "right": -0.6}
#: Folded and out to the sides: out of the head camera's view of the table.
REST_Q: dict[Hand, tuple[float, ...]] = {
    "left": (1.0 - 0.6, -0.5, 0.0, -2.6, 0.0, 2.4, 0.785),
    "right": (-1.0 + 0.6, -0.5, 0.0, -2.6, 0.0, 2.4, 0.785),
}
#: A working pose in front of the robot: IK's null space pulls towards it
#: (the rest pose, out to the side, would pull solutions into odd elbows).
NOMINAL_Q: dict[Hand, tuple[float, ...]] = {
    "left": (0.3 - 0.6, -0.6, 0.0, -2.4, 0.0, 1.9, 0.785),
    "right": (-0.3 + 0.6, -0.6, 0.0, -2.4, 0.0, 1.9, 0.785),
}
HEAD_HEIGHT = 1.45


@dataclass
class Arm:
    hand: Hand
    body: int
    lower: np.ndarray
    upper: np.ndarray
    rest: np.ndarray
    nominal: np.ndarray

    @property
    def span(self) -> np.ndarray:
        return np.asarray(self.upper - self.lower)


@dataclass
class Robot:
    client: int
    base: int
    head: int
    arms: dict[Hand, Arm]
    #: Base pose in the world: x, y, yaw.
    pose: tuple[float, float, float] = (0.0, 0.0, 0.0)
    torso_yaw: float = 0.0
    pan: float = 0.0
    tilt: float = 0.6
    gaze_target: tuple[float, float, float] | None = None
    finger_width: dict[Hand, float] = field(default_factory=lambda: {"left": 0.08, "right": 0.08})
    #: Called at each collision check and IK solve: a planning copy's worker
    #: gives way there to the control loop's tick (`core.jobs.Foreground`).
    give_way: Callable[[], None] = no_wait

    @classmethod
    def build(cls, client: int, pose: tuple[float, float, float]) -> Robot:
        base_col = p.createCollisionShape(p.GEOM_BOX, halfExtents=[0.22, 0.3, 0.27], physicsClientId=client)
        base_vis = p.createVisualShape(p.GEOM_BOX, halfExtents=[0.22, 0.3, 0.27], rgbaColor=[0.3, 0.3, 0.35, 1],
                                       physicsClientId=client)
        base = p.createMultiBody(0, base_col, base_vis, [pose[0] - 0.2, pose[1], 0.27], physicsClientId=client)
        head_vis = p.createVisualShape(p.GEOM_BOX, halfExtents=[0.06, 0.1, 0.05], rgbaColor=[0.9, 0.9, 0.9, 1],
                                       physicsClientId=client)
        head = p.createMultiBody(0, -1, head_vis, [pose[0] - 0.1, pose[1], HEAD_HEIGHT], physicsClientId=client)
        p.setAdditionalSearchPath(pybullet_data.getDataPath(), physicsClientId=client)
        flags = p.URDF_USE_SELF_COLLISION | p.URDF_USE_SELF_COLLISION_EXCLUDE_ALL_PARENTS
        arms: dict[Hand, Arm] = {}
        for hand in HANDS:
            body = p.loadURDF("franka_panda/panda.urdf", [0, 0, MOUNT_Z], useFixedBase=True, flags=flags,
                              physicsClientId=client)
            info = [p.getJointInfo(body, j, physicsClientId=client) for j in ARM_JOINTS]
            lower = np.array([i[8] for i in info])
            upper = np.array([i[9] for i in info])
            arms[hand] = Arm(hand, body, lower, upper, np.array(REST_Q[hand]), np.array(NOMINAL_Q[hand]))
            for link in range(-1, 2):
                p.setCollisionFilterPair(body, base, link, -1, 0, physicsClientId=client)
        robot = cls(client, base, head, arms)
        robot.place(pose)
        for hand in HANDS:
            robot.set_q(hand, robot.arms[hand].rest)
            robot.set_fingers(hand, 0.08)
        return robot

    # -- kinematic parts -------------------------------------------------------
    def place(self, pose: tuple[float, float, float], torso_yaw: float | None = None) -> None:
        """Put the base (and everything on it) at `pose` = (x, y, yaw)."""
        self.pose = pose
        if torso_yaw is not None:
            self.torso_yaw = torso_yaw
        yaw = pose[2]
        c = self.client
        p.resetBasePositionAndOrientation(self.base, self._to_world(-0.2, 0, 0.27, yaw),
                                          p.getQuaternionFromEuler([0, 0, yaw]), physicsClientId=c)
        for hand, arm in self.arms.items():
            arm_yaw = yaw + self.torso_yaw + MOUNT_YAW[hand]
            mx, my = MOUNT[hand]
            pos = self._to_world(mx * math.cos(self.torso_yaw) - my * math.sin(self.torso_yaw),
                                 mx * math.sin(self.torso_yaw) + my * math.cos(self.torso_yaw), MOUNT_Z, yaw)
            p.resetBasePositionAndOrientation(arm.body, pos, p.getQuaternionFromEuler([0, 0, arm_yaw]),
                                              physicsClientId=c)
        self._place_head()

    def _to_world(self, lx: float, ly: float, z: float, yaw: float) -> list[float]:
        x, y, _ = self.pose
        return [x + lx * math.cos(yaw) - ly * math.sin(yaw), y + lx * math.sin(yaw) + ly * math.cos(yaw), z]

    def look_at(self, target: tuple[float, float, float] | None) -> None:
        """Point the head (pan, tilt) at a world point; None: straight ahead."""
        self.gaze_target = target
        hx, hy, hz = self.head_position()
        if target is None:
            self.pan, self.tilt = 0.0, 0.6
        else:
            dx, dy, dz = target[0] - hx, target[1] - hy, target[2] - hz
            self.pan = math.atan2(dy, dx) - self.pose[2]
            self.tilt = math.atan2(-dz, math.hypot(dx, dy))
        self._place_head()

    def head_position(self) -> tuple[float, float, float]:
        x, y, z = self._to_world(-0.1, 0, HEAD_HEIGHT, self.pose[2])
        return (x, y, z)

    def camera_axes(self) -> tuple[np.ndarray, np.ndarray]:
        """The camera's viewing direction and up vector in the world."""
        yaw = self.pose[2] + self.pan
        forward = np.array([math.cos(yaw) * math.cos(self.tilt), math.sin(yaw) * math.cos(self.tilt),
                            -math.sin(self.tilt)])
        up = np.array([math.cos(yaw) * math.sin(self.tilt), math.sin(yaw) * math.sin(self.tilt),
                       math.cos(self.tilt)])
        return forward, up

    def _place_head(self) -> None:
        orn = p.getQuaternionFromEuler([0, self.tilt, self.pose[2] + self.pan])
        p.resetBasePositionAndOrientation(self.head, self.head_position(), orn, physicsClientId=self.client)

    # -- arms --------------------------------------------------------------------
    def q(self, hand: Hand) -> np.ndarray:
        states = p.getJointStates(self.arms[hand].body, ARM_JOINTS, physicsClientId=self.client)
        return np.array([s[0] for s in states])

    def set_q(self, hand: Hand, q: np.ndarray | tuple[float, ...]) -> None:
        """Teleport an arm (planning, resets); execution uses `drive`."""
        p.resetJointStatesMultiDof(self.arms[hand].body, ARM_JOINTS, [[float(v)] for v in q],
                                   physicsClientId=self.client)

    def drive(self, hand: Hand, q: np.ndarray, fingers: float | None = None) -> None:
        """Position-control targets for one arm (and its fingers)."""
        arm = self.arms[hand]
        p.setJointMotorControlArray(arm.body, ARM_JOINTS, p.POSITION_CONTROL, targetPositions=list(map(float, q)),
                                    forces=[200.0] * 7, positionGains=[0.8] * 7, physicsClientId=self.client)
        width = self.finger_width[hand] if fingers is None else fingers
        self.finger_width[hand] = width
        p.setJointMotorControlArray(arm.body, FINGER_JOINTS, p.POSITION_CONTROL, targetPositions=[width / 2] * 2,
                                    forces=[40.0] * 2, physicsClientId=self.client)

    def set_fingers(self, hand: Hand, width: float) -> None:
        self.finger_width[hand] = width
        for j in FINGER_JOINTS:
            p.resetJointState(self.arms[hand].body, j, width / 2, physicsClientId=self.client)

    def hold_still(self) -> None:
        """Keep both arms where they are now (a pause: no drift, no finish)."""
        for hand in HANDS:
            self.drive(hand, self.q(hand))

    def ee_pose(self, hand: Hand) -> tuple[np.ndarray, np.ndarray]:
        state = p.getLinkState(self.arms[hand].body, EE_LINK, computeForwardKinematics=True,
                               physicsClientId=self.client)
        return np.array(state[4]), np.array(state[5])

    def links(self) -> list[tuple[int, int]]:
        """(body, link) of every arm link, for collision queries."""
        return [(arm.body, link) for arm in self.arms.values() for link in range(-1, 12)]
