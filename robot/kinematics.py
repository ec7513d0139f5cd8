"""Inverse kinematics for one arm: PyBullet's damped least squares from
several seeds, each result checked by forward kinematics, joint limits and
(optionally) collisions.  Runs in a planning scene; leaves the arm where it
found it."""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable

import numpy as np
import pybullet as p

from core.world import Hand
from robot.body import ARM_JOINTS, EE_LINK, Robot

POS_TOL = 0.01  # metres
#: A solution further off than this is finished by the plain solver: a
#: side grasp leaves the fingers 5 mm either side of a carton.
FINE_TOL = 0.001
#: ... and one turned further than this (radians; 0.05 tilts 10 cm long fingers by 5 mm).
FINE_ORN_TOL = 0.02
ORN_TOL = 0.12  # radians
#: A goal with a shoulder joint (joints 1 and 2) nearer its limit than this
#: (radians) is taken only when no other pose of the approach has one: the
#: whole arm swings round to get there, a narrow way that RRTConnect missed
#: in 1 s (bench/motion.py's query 54, 0.09 and 0.04 rad from the limits;
#: the next turn's goal took 50 ms).  The wrist's joints often end near
#: theirs (the experiments' grasps), and turn on the spot.
SHOULDER_MARGIN = 0.1
#: How far the grasp target can get from the shoulder (the panda_link1
#: frame, where joints 1 and 2's axes meet), whatever the joints: from
#: there the chain is three pieces of fixed length (panda.urdf: 0.316 and
#: 0.0825 m to joint 4, 0.0825 and 0.384 m to the wrist, 0.088 and
#: 0.107 + 0.105 m to the grasp target, each pair at right angles).
REACH = math.hypot(0.316, 0.0825) + math.hypot(0.0825, 0.384) + math.hypot(0.088, 0.212)


def side_grasp_orn(yaw: float = 0.0, roll: float = 0.0) -> tuple[float, ...]:
    """The hand horizontal, approaching along `yaw` (world), fingers across;
    `roll` turns the fingers about the approach axis (vertical for rims)."""
    return tuple(p.getQuaternionFromEuler([roll, math.pi / 2, yaw]))


def top_grasp_orn(yaw: float = 0.0) -> tuple[float, ...]:
    """The hand pointing down; `yaw` turns the fingers' closing axis from
    world y (0) towards world x (pi/2)."""
    return tuple(p.getQuaternionFromEuler([math.pi, 0.0, yaw]))


def orn_error(a: tuple[float, ...] | np.ndarray, b: tuple[float, ...] | np.ndarray) -> float:
    dot = abs(float(np.dot(np.asarray(a), np.asarray(b))))
    return 2 * math.acos(min(1.0, dot))


def _ik(robot: Robot, hand: Hand, pos: tuple[float, ...] | np.ndarray, orn: tuple[float, ...] | np.ndarray,
        rest: list[float] | None, iterations: int = 200) -> np.ndarray | None:
    """One damped-least-squares solve from the arm's current joints, checked
    by forward kinematics.  With `rest`, PyBullet's null-space variant pulls
    towards it (nicer poses, but it stalls in front of the shoulder); without,
    the plain solver.  A target beyond `REACH` is answered without a solve:
    no joints put the hand within `POS_TOL` of it (half of the geometric
    check's solves, each about 1.5 ms of 200 iterations)."""
    if beyond_reach(robot, hand, pos):
        return None
    q, err, turn = _solve(robot, hand, pos, orn, rest, iterations)
    if err > POS_TOL or turn > ORN_TOL:
        return None
    if err > FINE_TOL or turn > FINE_ORN_TOL:  # the null-space pull stalls short: the plain solver finishes
        q_fine, fine_err, fine_turn = _solve(robot, hand, pos, orn, None, iterations)
        if fine_err <= max(err, FINE_TOL) and fine_turn <= max(turn, FINE_ORN_TOL) and (fine_err, fine_turn) != (err, turn):
            return q_fine
        robot.set_q(hand, q)
    return q


def beyond_reach(robot: Robot, hand: Hand, pos: tuple[float, ...] | np.ndarray) -> bool:
    """True when no joints bring `hand` within `POS_TOL` of `pos`."""
    shoulder = p.getLinkState(robot.arms[hand].body, 0, computeForwardKinematics=True, physicsClientId=robot.client)[4]
    return math.dist(shoulder, tuple(pos)) > REACH + POS_TOL


def _solve(robot: Robot, hand: Hand, pos: tuple[float, ...] | np.ndarray, orn: tuple[float, ...] | np.ndarray,
           rest: list[float] | None, iterations: int) -> tuple[np.ndarray, float, float]:
    """PyBullet's solve from the arm's current joints, clipped to the joint
    limits and left on the arm: the joints, and how far (metres) and how
    turned (radians) the hand is from (pos, orn) there."""
    robot.give_way()
    arm = robot.arms[hand]
    c = robot.client
    if rest is not None:
        lower = [*arm.lower, 0.0, 0.0]
        upper = [*arm.upper, 0.04, 0.04]
        sol = p.calculateInverseKinematics(arm.body, EE_LINK, list(pos), list(orn), lowerLimits=lower,
                                           upperLimits=upper, jointRanges=[u - lo for u, lo in zip(upper, lower, strict=True)],
                                           restPoses=[*rest, 0.02, 0.02], maxNumIterations=iterations,
                                           residualThreshold=1e-5, physicsClientId=c)
    else:
        sol = p.calculateInverseKinematics(arm.body, EE_LINK, list(pos), list(orn), maxNumIterations=iterations,
                                           residualThreshold=1e-5, physicsClientId=c)
    q: np.ndarray = np.clip(np.array(sol[: len(ARM_JOINTS)]), arm.lower, arm.upper)  # FK judges the clipped pose
    robot.set_q(hand, q)
    got_pos, got_orn = robot.ee_pose(hand)
    return q, float(np.linalg.norm(got_pos - np.asarray(pos))), orn_error(got_orn, orn)


def _cost(q: np.ndarray, lower: np.ndarray, upper: np.ndarray, near: np.ndarray) -> float:
    """Prefer configurations away from the joint limits (room to move on)
    and close to the arm's working pose (elbow up, wrist in front)."""
    margin = np.minimum(q - lower, upper - q) / (upper - lower)
    return float(-4.0 * np.min(margin[:6]) + 0.3 * np.linalg.norm((q - near)[:6]))  # the last joint only turns the hand


def line_ik(robot: Robot, hand: Hand, pos: tuple[float, ...] | np.ndarray, orn: tuple[float, ...] | np.ndarray,
            *, step: float = 0.01) -> list[np.ndarray] | None:
    """Joint waypoints moving the hand on a straight line to (pos, orn), each
    solved from the previous one; None when a waypoint has no solution."""
    before = robot.q(hand)
    start, start_orn = robot.ee_pose(hand)
    goal = np.asarray(pos, dtype=float)
    n = max(1, int(np.ceil(np.linalg.norm(goal - start) / step)))
    out = [before]
    try:
        for k in range(1, n + 1):
            target = start + (goal - start) * (k / n)
            t_orn = p.getQuaternionSlerp(list(start_orn), list(orn), k / n)
            q = _ik(robot, hand, target, t_orn, list(out[-1]), iterations=100)
            if q is None:
                robot.set_q(hand, out[-1])
                q = _ik(robot, hand, target, t_orn, None, iterations=100)
            if q is None or np.max(np.abs(q - out[-1])) > 0.35:
                return None
            out.append(q)
        if orn_error(robot.ee_pose(hand)[1], orn) > ORN_TOL:
            return None
        return out
    finally:
        robot.set_q(hand, before)


def solve_ik(robot: Robot, hand: Hand, pos: tuple[float, ...] | np.ndarray, orn: tuple[float, ...] | np.ndarray,
             *, seeds: int = 6, rng: np.random.Generator | None = None,
             collision_fn: Callable[[np.ndarray], bool] | None = None,
             seed_q: np.ndarray | None = None) -> np.ndarray | None:
    """A joint configuration putting the hand at (pos, orn), or None."""
    arm = robot.arms[hand]
    rng = rng or np.random.default_rng(0)
    before = robot.q(hand)
    starts = [arm.nominal, before if seed_q is None else seed_q]
    starts += [rng.uniform(arm.lower, arm.upper) for _ in range(max(0, seeds - 2))]
    found: list[tuple[float, np.ndarray]] = []
    try:
        for start in starts:
            for nullspace in (True, False):
                robot.set_q(hand, start)
                q = _ik(robot, hand, pos, orn, list(arm.nominal) if nullspace else None)
                if q is None:
                    continue
                if collision_fn is not None and collision_fn(q):
                    continue
                found.append((_cost(q, arm.lower, arm.upper, arm.nominal), q))
                break
            if len(found) >= 5:
                break
        return min(found, key=lambda f: f[0])[1] if found else None
    finally:
        robot.set_q(hand, before)


def shoulder_at_limit(robot: Robot, hand: Hand, q: np.ndarray) -> bool:
    """Is joint 1 or 2 within `SHOULDER_MARGIN` of a limit at `q`?"""
    arm = robot.arms[hand]
    return bool(np.any(np.minimum(q[:2] - arm.lower[:2], arm.upper[:2] - q[:2]) < SHOULDER_MARGIN))


def first_goal(robot: Robot, hand: Hand, poses: Iterable[tuple[tuple[float, ...] | np.ndarray, tuple[float, ...]]],
               *, seeds: int, collision_fn: Callable[[np.ndarray], bool], seed_q: np.ndarray,
               seed: int = 0) -> np.ndarray | None:
    """The joints for the first of `poses` (an approach and its turns,
    cheapest first) that `solve_ik` solves with the shoulder clear of its
    limits; else the first solved at all; None when none is."""
    fallback = None
    for pos, orn in poses:
        q = solve_ik(robot, hand, pos, orn, seeds=seeds, collision_fn=collision_fn, seed_q=seed_q,
                     rng=np.random.default_rng(seed))
        if q is None:
            continue
        if not shoulder_at_limit(robot, hand, q):
            return q
        if fallback is None:
            fallback = q
    return fallback
