"""From a behaviour triple to the grounded PDDL action that performs it.

This is where the robot's choices are made: which arm (the paper's rule:
the free hand nearest the object, preferring one that can reach it and is
not blocked), which table the action happens at, which appliance `button`
means, and which PDDL action a verb becomes for the object kinds involved.
"""

from __future__ import annotations

from core.actions import GroundAction
from core.language import VERB, Behaviour, as_behaviour
from core.reasons import Reason, ReasonKind
from core.world import HANDS, Hand, World


def choose_hand(world: World, name: str) -> Hand:
    """The free hand nearest `name`, among the hands that reach it (a free
    hand that cannot reach is no use: the repair frees one that can),
    preferring one whose approach is unblocked; with both hands full, the
    nearest hand (the one a repair should free)."""
    obj = world.get(name)
    reach = obj.reachable_by if obj is not None else HANDS
    free = world.free_hands()

    def key(h: Hand) -> tuple[bool, bool, bool, float, int]:
        return (h not in reach, h not in free, bool(world.blockers_of(name, h)),
                world.hand_distance(name, h), HANDS.index(h) * -1)

    return min(HANDS, key=key)


def ground(world: World, behaviour: Behaviour | tuple[str, str, str],
           prefer: Hand | None = None) -> GroundAction | Reason:
    """The action for `behaviour` in `world`, or why there is none (an object
    that does not exist, an object of the wrong kind for the verb).  A grasp
    takes the `prefer`red hand when it is free and reaches the object (the
    executive prefers the hand on the side the object is going to)."""
    b = as_behaviour(behaviour)
    here = world.robot.at
    subject = _resolve(world, b.subject, b.verb)
    target = subject if b.object == b.subject else _resolve(world, b.object, b.verb)
    missing = unknown_names(world, b)
    if missing:
        return Reason(ReasonKind.NOT_FOUND, f"'{missing[0]}' is not in the world", objects=missing)
    assert subject is not None and target is not None
    if b.verb == "go":
        if subject not in world.tables:
            return _wrong_kind(subject, "a table to drive to")
        return GroundAction(b, "go", (here, subject))
    if b.verb == "push":
        return _ground_push(world, b, subject)
    if b.verb == "wait":
        inside = [o.name for o in world.objects if o.in_ == subject]
        if not inside:
            return Reason(ReasonKind.EMPTY, f"nothing is in '{subject}' to wait for", objects=(subject,))
        return GroundAction(b, "wait", (subject, inside[0], world.table_of(subject) or here))
    if subject in world.tables:
        return _wrong_kind(subject, "an object, not a table")
    if b.verb == "grasp":
        obj = world.get(subject)
        usable = prefer is not None and prefer in world.free_hands() and obj is not None and prefer in obj.reachable_by
        hand = prefer if usable and prefer is not None else choose_hand(world, subject)
        return GroundAction(b, "grasp", (subject, hand, world.table_of(subject) or here), hand)
    hand = world.hand_holding(subject) or choose_hand(world, subject)
    at = target if target in world.tables else (world.table_of(target) or here)
    if b.verb == "release":
        return GroundAction(b, "release", (subject, hand), hand)
    if b.verb == "locate":
        if target == subject:
            return GroundAction(b, "locate-back", (subject, hand, world.origin_of(subject) or here), hand)
        if target in world.tables:
            return GroundAction(b, "locate-table", (subject, hand, target), hand)
        kind = "locate-at-place" if "place" in world.affordances(target) else "locate-on"
        return GroundAction(b, kind, (subject, target, hand, at), hand)
    if b.verb == "move":
        if target in world.tables:
            return GroundAction(b, "move-to-table", (subject, hand, target), hand)
        return GroundAction(b, "move-to-item", (subject, target, hand, at), hand)
    if target in world.tables:
        return _wrong_kind(target, f"an object to {b.verb} into or onto, not a table")
    if b.verb == "pour":
        waters = "sprinkler" in world.affordances(subject) and "plant" in world.affordances(target)
        return GroundAction(b, "water" if waters else "pour", (subject, target, hand, at), hand)
    # the rest (sprinkle, squeeze, put, throw, and any verb declared with one
    # action of the subject, the object, the hand and the table) as declared
    (action,) = VERB[b.verb].pddl_actions
    return GroundAction(b, action, (subject, target, hand, at), hand)


def unknown_names(world: World, behaviour: Behaviour) -> tuple[str, ...]:
    """The names of `behaviour` that mean nothing in `world`."""
    return tuple(n for n in behaviour.names if _resolve(world, n, behaviour.verb) is None)


def _resolve(world: World, name: str, verb: str) -> str | None:
    """A behaviour's word to a world name: `table` is the robot's table,
    `button` the appliance's (resolved by the push grounding)."""
    if name in world or name in world.tables:
        return name
    if name == "table":
        return world.robot.at
    if name == "button" and verb == "push":
        return name
    return None


def _ground_push(world: World, b: Behaviour, subject: str) -> GroundAction | Reason:
    if subject == "button":
        appliances = [o for o in world.objects if "appliance" in o.affordances]
        if not appliances:
            return Reason(ReasonKind.NOT_FOUND, "no appliance with a button is in the world", objects=("button",))
        # the robot's table first, then one with something inside
        appliances.sort(key=lambda o: (world.table_of(o.name) != world.robot.at,
                                       not any(x.in_ == o.name for x in world.objects)))
        subject = appliances[0].name
    elif "appliance" not in world.affordances(subject):
        return _wrong_kind(subject, "an appliance (or its button) to push")
    free = world.free_hands()
    hand = min(HANDS, key=lambda h: (h not in free, world.hand_distance(subject, h)))
    return GroundAction(b, "push", (subject, hand, world.table_of(subject) or world.robot.at), hand)


def _wrong_kind(name: str, expected: str) -> Reason:
    return Reason(ReasonKind.WRONG_KIND, f"'{name}' is not {expected}", objects=(name,))
