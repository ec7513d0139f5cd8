"""How an arm's path is checked between its waypoints: no point of the arm
may move farther between two checks than the clearance that keeps it off
what stands near the path."""

from __future__ import annotations

import itertools

import numpy as np
import pybullet as p

from robot.body import EE_LINK
from robot.motion import CLEARANCE, DENSE, coarse_first, get_extend_fn, get_sweep_extend_fn, shortcut
from robot.scene import Scene
from tests.conftest import world


def _points(scene: Scene, hand: str, q: np.ndarray) -> np.ndarray:
    """Where every link of the arm, the hand and the fingertips are at `q`."""
    robot = scene.robot
    robot.set_q(hand, q)  # type: ignore[arg-type]
    body = robot.arms[hand].body  # type: ignore[index]
    return np.array([p.getLinkState(body, link, computeForwardKinematics=True, physicsClientId=scene.client)[4]
                     for link in range(EE_LINK + 1)])


def test_a_checked_path_moves_no_point_of_the_arm_more_than_its_sweep_between_checks() -> None:
    """The path an arm is sent along is checked often enough that no point
    of the arm moves farther between two checks than the clearance objects
    keep from it, not only every 0.01 rad of its largest joint: with every joint turning at once, that let a finger run 3 mm
    into a bottle between two checks 8 mm clear of it (random layout
    experiment3 11)."""
    scene = Scene(world([]), planning=True)
    try:
        arm = scene.robot.arms["left"]
        rng = np.random.default_rng(0)
        worst, dense_worst = 0.0, 0.0
        for _ in range(40):
            a = rng.uniform(arm.lower, arm.upper)
            b = np.clip(a + rng.uniform(-0.3, 0.3, a.shape), arm.lower, arm.upper)
            for extend, keep in ((get_sweep_extend_fn(DENSE), True), (get_extend_fn(DENSE), False)):
                pts = [_points(scene, "left", q) for q in [a, *extend(a, b)]]
                step = max(float(np.max(np.linalg.norm(y - x, axis=1))) for x, y in itertools.pairwise(pts))
                if keep:
                    worst = max(worst, step)
                else:
                    dense_worst = max(dense_worst, step)
        assert worst <= CLEARANCE, f"a point of the arm moved {worst * 1000:.1f} mm between two checks"
        assert dense_worst > CLEARANCE  # the joint step alone is what let the finger through
    finally:
        scene.close()


def test_a_path_is_checked_at_every_sweep_step_farthest_apart_first() -> None:
    """The path check visits every configuration the sweep puts on the
    path, each once, but spread out first (a path through something is
    found out after a few checks): the first two checked lie half the
    path apart, not next to each other."""
    rng = np.random.default_rng(1)
    path = [rng.uniform(-1, 1, 7) for _ in range(3)]
    extend = get_sweep_extend_fn(DENSE)
    along = [q for a, b in itertools.pairwise(path) for q in extend(a, b)]
    order = coarse_first(path, extend)
    assert len(along) > 16
    assert sorted(map(tuple, order)) == sorted(map(tuple, along))
    first, second = (next(i for i, q in enumerate(along) if np.array_equal(q, o)) for o in order[:2])
    assert abs(second - first) >= len(along) // 4, (first, second, len(along))


def test_an_unshortened_path_is_shortened_only_where_the_check_passes() -> None:
    """The last try's path (OMPL's, unshortened) is pulled straight only
    across what the given check passes: here nothing may cross x = 1.5
    below y = 0.5, so the corner at (1, 1) goes, the one at (2, 1) stays."""
    def free(a: np.ndarray, b: np.ndarray) -> bool:
        if (a[0] - 1.5) * (b[0] - 1.5) >= 0:
            return True
        t = (1.5 - a[0]) / (b[0] - a[0])
        return bool(a[1] + t * (b[1] - a[1]) >= 0.5)
    path = [np.array(v, dtype=float) for v in ((0, 0), (1, 1), (2, 1), (3, 0))]
    assert [tuple(q) for q in shortcut(path, free)] == [(0, 0), (2, 1), (3, 0)]
    assert [tuple(q) for q in shortcut(path, lambda a, b: True)] == [(0, 0), (3, 0)]
    assert [tuple(q) for q in shortcut(path, lambda a, b: False)] == [tuple(q) for q in path]
