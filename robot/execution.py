"""Running primitives on the live scene, one control step per `update()`.

Free-space motions are planned in the planning scene by a worker thread
while `update()` keeps returning RUNNING and the arms hold still, so the
caller's loop never blocks.  `pause()` stops the arms where they are;
the next `update()` after `resume()` replans the interrupted motion from
where the arm stopped.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pybullet as p

from core.actions import GroundAction
from core.jobs import Job
from core.ports import ExecStatus
from core.reasons import Reason, ReasonKind
from core.world import Hand
from robot.primitive_planning import CONTROL_DT, Planned, Planning, plan_primitive, plan_turn
from robot.scene import Scene
from robot.scene_state import Snapshot
from robot.skills import (
    Drive,
    Effect,
    Fingers,
    Grab,
    Home,
    LetGo,
    Line,
    Primitive,
    Reach,
    Turn,
    WaitFor,
    draw_back,
    primitives,
)
from robot.spots import CHOSEN_SPOT_ACTIONS, SET_DOWNS, set_down_spot

PUSH_LIMIT = 0.02  # metres an object a grasp approaches may be shoved before the motion stops
POUR_REACH = 0.12  # metres beyond a receptacle's footprint that a tilted object still pours into it
GRAB_REACH = 0.08  # metres from the hand beyond the object's half-diagonal: it is not between the fingers
DRIVE_SPEED = 0.8  # m/s
#: Metres and radians what a hand holds may be off its grip before the motion stops: a bread caught on
#: the toaster's slot turned 0.4 rad in the hand and was dragged on, into a soda (random layout toast 41).
SLIP_LIMIT = (0.02, 0.25)


class Execution:
    """One behaviour being executed on the live scene."""

    def __init__(self, live: Scene, planning: Planning, action: GroundAction, *, seed: int = 0,
                 park: tuple[Hand, ...] = ()) -> None:
        self.live, self.planning, self.action = live, planning, action
        #: Arms to bring back to rest first (one left wherever a pause stopped it).
        self.park = park
        self.rng = np.random.default_rng(seed)
        self.queue: list[Primitive] | None = None
        self.current: Primitive | None = None
        self.status = ExecStatus.RUNNING
        self.reason: Reason | None = None
        self.paused = False
        self._future: Job[Planned] | None = None
        self._traj: list[np.ndarray] | None = None
        self._i = 0
        self._t = 0.0
        #: What this execution holds (hand -> object): another hand taking it is a fault.
        self._holding = {h: v.name for h, v in live.held.items()}
        self._submitted_at = live.disturbances
        #: Where the objects a grasp's motion may touch stood when it started (a push moves them).
        self._watch: dict[str, tuple[float, ...]] = {}
        self._watch_faults = live.disturbances

    # -- control -------------------------------------------------------------
    def pause(self) -> None:
        """Stop the arms where they are; the motion is replanned on resume."""
        self.paused = True
        self.live.robot.hold_still()
        self._traj, self._future, self._i = None, None, 0

    def resume(self) -> None:
        self.paused = False

    def cancel(self) -> None:
        self.pause()
        if self.status is ExecStatus.RUNNING:
            self.status = ExecStatus.FAILURE
            self.reason = Reason(ReasonKind.PRECONDITION, "cancelled")

    @property
    def waiting_for_planner(self) -> bool:
        return self._future is not None and not self._future.done()

    def update(self) -> ExecStatus:
        """One control step's worth of commands; the caller steps the scene."""
        if self.status is not ExecStatus.RUNNING:
            return self.status
        changed = self._changed()
        if changed is not None:
            self._fail(changed)
            return self.status
        if self.paused:
            self.live.robot.hold_still()
            return self.status
        if self.queue is None:
            # the poses come from the planning copy of this moment, in the worker: no tick waits for them
            if self._future is None:
                self._future = self._submit(self.live.snapshot(), self._primitives)
            if not self._future.done():
                self.live.robot.hold_still()
                return self.status
            planned = self._result(self._future)
            if planned.reason is not None:
                self._fail(planned.reason)
                return self.status
            self.queue = [*(prim for h in self.park for prim in draw_back(self.live, h)), *planned.prims]
            self._future = None
        if self.current is None:
            if not self.queue:
                missed = self._missed_effect()
                if missed is not None:
                    self._fail(missed)
                    return self.status
                self.status = ExecStatus.SUCCESS
                return self.status
            self.current = self.queue.pop(0)
            self._t = 0.0
        done = self._run(self.current)
        self._t += CONTROL_DT
        if done:
            self.current, self._traj, self._future, self._i = None, None, None, 0
        return self.status

    def _changed(self) -> Reason | None:
        """A fault under this execution: what it acts on is gone, or what it
        held is no longer in its hand."""
        live = self.live
        gone = next((n for n in self.action.items if n not in live.bodies and n not in live.tables), None)
        if gone is not None:
            return Reason(ReasonKind.DISTURBED, f"'{gone}' is gone", objects=(gone,))
        for hand, name in self._holding.items():
            held = live.held.get(hand)
            if held is None or held.name != name:
                return Reason(ReasonKind.DISTURBED, f"'{name}' is no longer in the {hand} hand", objects=(name,),
                              hand=hand)
            off, turn = grip_error(live, hand)
            if off > SLIP_LIMIT[0] or turn > SLIP_LIMIT[1]:
                # caught on something: stop, hold it where it hangs, and let the executive look and check again
                live.regrip(hand)
                return Reason(ReasonKind.DISTURBED, f"'{name}' slipped in the {hand} hand ({100 * off:.0f} cm, "
                              f"{turn:.2f} rad)", objects=(name,), hand=hand)
        return None

    def _missed_effect(self) -> Reason | None:
        """What a throw or a put was for, checked at its end: the object in
        the box or appliance (someone may have taken it out again, or it
        bounced off the rim)."""
        if self.action.action not in ("throw", "put") or len(self.action.items) < 2:
            return None
        x, y = self.action.items[0], self.action.items[1]
        if x in self.live.bodies and y in self.live.bodies and self.live.inside_of(x) != y:
            return Reason(ReasonKind.DISTURBED, f"'{x}' is not in '{y}' after the {self.action.action}",
                          objects=(x, y))
        return None

    def _result(self, job: Job[Planned]) -> Planned:
        """The plan, or a failure when it was made for a world a fault has since
        changed (the planning copy lost an object under the job)."""
        try:
            return job.result()
        except (KeyError, p.error) as exc:
            if self.live.disturbances == self._submitted_at:
                raise
            return Planned([], Reason(ReasonKind.DISTURBED, f"the world changed while planning ({exc})"))

    def _submit(self, snap: Snapshot, job: Callable[[Scene], Planned]) -> Job[Planned]:
        self._submitted_at = self.live.disturbances
        return self.planning.submit(snap, job)

    def _primitives(self, scene: Scene) -> Planned:
        """The action's primitives, in the planning copy.  A set-down no check
        chose a spot for (going home) keeps the spot it goes to, so that a
        failure there rules it out (`_veto_spot`) and a second try goes elsewhere."""
        action, x = self.action, self.action.args[0] if self.action.args else ""
        if action.action in SET_DOWNS and x not in scene.spot_chosen:
            spot = set_down_spot(scene, action, self.rng)
            if spot is not None:
                scene.spot_chosen[x] = spot
        return Planned([], prims=primitives(scene, action, self.rng))

    def _veto_spot(self, reason: Reason) -> Reason:
        """A carry or a set-down the arm cannot plan in the world as it is now,
        though the check planned it a moment before (something settled or
        was bumped since): its spot is ruled out, and the failure is the
        world's change, which the executive answers by checking again (the
        check picks another spot)."""
        x = self.action.args[0] if self.action.args else ""
        if self.action.action not in CHOSEN_SPOT_ACTIONS \
                or reason.kind not in (ReasonKind.NO_PATH, ReasonKind.UNREACHABLE) or x not in self.live.spot_chosen:
            return reason
        self.live.spot_vetoes.setdefault(x, []).append(self.live.spot_chosen.pop(x))
        return Reason(ReasonKind.DISTURBED, f"{reason.message} (the spot chosen for it no longer fits: ruled out)",
                      objects=reason.objects, hand=reason.hand)

    def _fail(self, reason: Reason) -> bool:
        self.status, self.reason = ExecStatus.FAILURE, reason
        self.live.robot.hold_still()
        return True

    def _run(self, prim: Primitive) -> bool:
        live, robot = self.live, self.live.robot
        if isinstance(prim, Reach | Line | Home):
            return self._follow(prim)
        if isinstance(prim, Fingers):
            robot.drive(prim.hand, robot.q(prim.hand), fingers=prim.width)
            return self._t >= 0.25
        if isinstance(prim, Grab):
            if not self._within_fingers(prim.hand, prim.name):
                return self._fail(Reason(ReasonKind.DISTURBED, f"'{prim.name}' is no longer where the {prim.hand} "
                                         "hand went for it", objects=(prim.name,), hand=prim.hand))
            live.attach(prim.hand, prim.name)
            live.keep_clear.pop(prim.name, None)
            self._holding[prim.hand] = prim.name
            return True
        if isinstance(prim, LetGo):
            if self._t == 0.0:
                live.detach(prim.hand)  # which forgets the spots chosen for what it held
                self._holding.pop(prim.hand, None)
            return self._t >= prim.settle
        if isinstance(prim, Turn):
            return self._follow(prim)
        if isinstance(prim, Effect):
            if prim.kind != "start" and not self._over(prim.subject, prim.target):
                return self._fail(Reason(ReasonKind.DISTURBED, f"'{prim.target}' is no longer under '{prim.subject}'",
                                         objects=(prim.target,)))
            apply_effect(live, prim)
            return True
        if isinstance(prim, WaitFor):
            a = live.attrs[prim.appliance]
            if a.running_until is None:
                return True
            if self._t > prim.limit:
                return self._fail(Reason(ReasonKind.NOT_RUNNING, f"'{prim.appliance}' did not finish"))
            return False
        if isinstance(prim, Drive):
            return self._drive(prim)
        raise AssertionError(prim)

    def _follow(self, prim: Reach | Line | Home | Turn) -> bool:
        robot = self.live.robot
        if self._traj is None:
            if self._future is None:
                job = plan_turn(prim) if isinstance(prim, Turn) else plan_primitive(self.planning, prim)
                self._future = self._submit(self.live.snapshot(), job)
            if not self._future.done():
                robot.hold_still()
                return False
            planned = self._result(self._future)
            if planned.reason is not None:
                return self._fail(self._veto_spot(planned.reason))
            self._traj, self._i = planned.trajectory, 0
            watched = (self.action.args[0], *prim.allow, *(prim.touch if isinstance(prim, Line) else ())) \
                if self.action.action == "grasp" and not isinstance(prim, Turn) else ()
            self._watch = {n: self.live.position(n)[:2] for n in watched
                           if n in self.live.bodies and n not in {h.name for h in self.live.held.values()}}
            self._watch_faults = self.live.disturbances
        pushed = next((n for n, xy in self._watch.items()
                       if n in self.live.bodies and math.dist(xy, self.live.position(n)[:2]) > PUSH_LIMIT), None)
        if pushed is not None and self.live.disturbances != self._watch_faults:
            # not the hand: someone moved it (the executive looks, then checks the behaviour again)
            return self._fail(Reason(ReasonKind.DISTURBED, f"'{pushed}' was moved while the {prim.hand} hand "
                                     "went for it", objects=(pushed,), hand=prim.hand))
        if pushed is not None and not any(h.name == pushed for h in self.live.held.values()):
            # the hand is shoving what it goes for (the approach is off): stop before it falls, and let
            # repair (not a blind retry of the same motion) decide what comes next
            return self._fail(Reason(ReasonKind.NO_PATH, f"the {prim.hand} hand pushed '{pushed}'",
                                     objects=(pushed,), hand=prim.hand))
        if self._i < len(self._traj):
            robot.drive(prim.hand, self._traj[self._i])
            self._i += 1
            return False
        # settle: until the arm is within 0.03 rad of the end, at most 0.5 s
        self._i += 1
        err = float(np.max(np.abs(robot.q(prim.hand) - self._traj[-1]))) if self._traj else 0.0
        return err < 0.03 or self._i > len(self._traj) + 30

    def _drive(self, prim: Drive) -> bool:
        robot = self.live.robot
        goal = self.live.tables[prim.table].to_world(*prim.shift)
        x, y, yaw = robot.pose
        d = float(np.hypot(goal[0] - x, goal[1] - y))
        step = DRIVE_SPEED * CONTROL_DT
        if d <= step:
            robot.place((goal[0], goal[1], yaw))
            return True
        robot.place((x + (goal[0] - x) * step / d, y + (goal[1] - y) * step / d, yaw))
        robot.hold_still()
        return False


    def _over(self, x: str, y: str) -> bool:
        """The poured (sprinkled, watered) `x` is over `y` (someone may have moved `y` away meanwhile)."""
        (xx, xy, _), (yx, yy, _) = self.live.position(x), self.live.position(y)
        half = self.live.shapes[y].half
        return abs(xx - yx) < half[0] + POUR_REACH and abs(xy - yy) < half[1] + POUR_REACH

    def _within_fingers(self, hand: Hand, name: str) -> bool:
        """The object is still between the fingers (someone may have moved it
        while the hand approached)."""
        ee, _ = self.live.robot.ee_pose(hand)
        return bool(np.linalg.norm(np.asarray(self.live.position(name)) - np.asarray(ee)) <
                    GRAB_REACH + float(np.linalg.norm(self.live.shapes[name].half)))


def grip_error(scene: Scene, hand: Hand) -> tuple[float, float]:
    """How far (metres, radians) what `hand` holds is from where its grip
    holds it: near zero, unless it caught on something and slipped."""
    want_pos, want_orn = scene.held_pose(hand)
    pos, orn = scene.pose(scene.held[hand].name)
    turn = p.getDifferenceQuaternion(list(want_orn), list(orn))
    return math.dist(pos, want_pos), 2.0 * math.acos(min(1.0, abs(turn[3])))


def apply_effect(scene: Scene, e: Effect) -> None:
    a = scene.attrs[e.target]
    if e.kind == "contents" and e.subject not in a.contains:
        a.contains.append(e.subject)
    elif e.kind == "water":
        a.watered = True
    elif e.kind == "start":
        a.running_until = scene.time + 3.0
