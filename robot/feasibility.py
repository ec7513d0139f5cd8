"""The internal simulator's geometric check (`planning.internal_sim.GeometricCheck`):
can the arm do this behaviour in the scene as it is, and if not, why?

It runs the behaviour's primitives kinematically in the planning scene,
inside `saved()` so nothing changes: the approach corridor (what stands in
front: `obstructed by pepper`), IK for every pose (`unreachable`), and an
OMPL path for every free-space motion (`no path`)."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager

import numpy as np

from core.actions import GroundAction
from core.language import Behaviour
from core.reasons import Reason, ReasonKind
from core.world import World
from robot.execution import Planned, Planning, plan_primitive, plan_turn
from robot.geometry import corridor_blockers
from robot.scene import Scene
from robot.scene_state import Snapshot
from robot.skills import SET_DOWNS, Grab, Home, LetGo, Line, Reach, Turn, carry_spot, primitives, set_down_spot

#: Set-down spots tried before a locate's geometric failure is final.
SPOT_TRIES = 10


class ArmFeasibility:
    """A `GeometricCheck` over a planning scene; `snapshot` says what the
    live scene shows (the caller refreshes it from the main loop)."""

    def __init__(self, planning: Planning, snapshot: Callable[[], Snapshot], *, seed: int = 0) -> None:
        self.planning, self.snapshot, self.seed = planning, snapshot, seed
        self.checks = 0

    def check(self, world: World, action: GroundAction) -> Reason | None:
        self.checks += 1
        planned = self.planning.run_now(self.snapshot(), lambda scene: self._check(scene, action))
        return planned.reason

    def _check(self, scene: Scene, action: GroundAction) -> Planned:
        with _what_if(scene):
            return Planned([], self._reason(scene, action))

    def _reason(self, scene: Scene, action: GroundAction) -> Reason | None:
        missing = [n for n in action.items if n not in scene.bodies and n not in scene.tables and n != "button"]
        if missing:
            return Reason(ReasonKind.NOT_FOUND, f"'{missing[0]}' is not in the scene", objects=(missing[0],))
        if action.action == "grasp":
            target = action.args[0]
            blockers = corridor_blockers(scene, target)
            if blockers:
                return Reason(ReasonKind.OBSTRUCTED, f"'{target}' is obstructed by {', '.join(map(repr, blockers))}",
                              objects=blockers, hand=action.hand)
        if action.hand is not None and action.hand not in scene.held and action.action not in ("grasp", "push"):
            return None  # the symbolic check owns "not held"
        reason = None
        for _ in range(SPOT_TRIES):
            with _what_if(scene):
                reason = self._run(scene, action)
                if reason is None and action.action in SET_DOWNS and action.hand is not None:
                    # the whole set-down: the hand must also let go there and draw back
                    x = action.args[0]
                    reason = self._run(scene, GroundAction(Behaviour(x, "release", x), "release", (x, action.hand),
                                                           action.hand))
            rng = np.random.default_rng(self.seed)
            spot = carry_spot(scene, action, rng) if action.action == "move-to-table" \
                else set_down_spot(scene, action, rng)
            if spot is not None and reason is None and action.action in SET_DOWNS:
                scene.spot_chosen[action.args[0]] = spot  # the execution puts it down here
            if reason is None or spot is None or reason.kind not in (ReasonKind.NO_PATH, ReasonKind.UNREACHABLE):
                return reason
            # the arm cannot put it down there: another spot on the table, if any
            scene.spot_vetoes.setdefault(action.args[0], []).append(spot)
        return reason

    def _run(self, scene: Scene, action: GroundAction) -> Reason | None:
        rng = np.random.default_rng(self.seed)
        for prim in primitives(scene, action, rng):
            if isinstance(prim, Reach | Line | Home):
                out = plan_primitive(self.planning, prim)(scene)
                if out.reason is not None:
                    return out.reason
                if out.trajectory:
                    scene.robot.set_q(prim.hand, out.trajectory[-1])
                    scene.follow_held()
            elif isinstance(prim, Turn):
                out = plan_turn(prim)(scene)
                if out.reason is not None:
                    return out.reason
            elif isinstance(prim, Grab):
                scene.attach(prim.hand, prim.name)
            elif isinstance(prim, LetGo):
                scene.held.pop(prim.hand, None)
        return None


@contextmanager
def _what_if(scene: Scene) -> Iterator[None]:
    """Poses, joints, what the hands hold and which hand passes through what
    all restored on exit: a check grabs and lets go kinematically."""
    held, ghosts = dict(scene.held), frozenset(scene.ghosts)
    try:
        with scene.saved():
            yield
    finally:
        scene.held = held
        scene.set_ghosts(ghosts)
