"""What is already done: a behaviour or a whole part whose effect holds in
the world, read from each verb's declared effect (`Verb.achieves`).

The executive never executes work whose end state already holds: an
interrupted behaviour that took effect before the pause, and parts a new
sequence restates that the user (or the robot) already did.
"""

from __future__ import annotations

from collections.abc import Sequence

from core.language import VERB, Behaviour
from core.world import World


def already_done(world: World, b: Behaviour) -> bool:
    """An interrupted behaviour whose effect already holds (the hand closed
    on the object before the pause): nothing left to execute."""
    obj = world.get(b.subject)
    if obj is None:
        return False
    if b.verb == "grasp":
        return obj.hand is not None
    if b.verb == "locate":  # set down where the behaviour puts it (anywhere, for back at its place)
        if obj.hand is None or not obj.set_down:
            return False
        if b.object == b.subject:
            return True
        if b.object == "table":
            return any(n in world.tables for n in obj.near)
        return b.object in obj.near
    if VERB[b.verb].achieves == "inside":
        return obj.hand is None and obj.in_ == b.object
    return False


def holds(world: World, b: Behaviour) -> bool | None:
    """Does the declared effect of `b` hold?  None: it declares none that
    the world shows."""
    effect = VERB[b.verb].achieves if b.verb in VERB else None
    x, y = world.get(b.subject), world.get(b.object)
    if effect is None or (effect == "on" and (b.object == b.subject or y is None)):
        return None
    if x is None or effect == "unknown":
        return False
    if effect == "inside":
        return x.hand is None and x.in_ == b.object
    if effect == "on":
        return x.hand is None and b.object in (x.on, x.in_)
    if effect == "hand":
        return x.hand is None
    # applied: contents, or water for what takes it
    if y is None:
        return False
    return y.watered if "plant" in y.affordances else b.subject in y.contains


def part_achieved(world: World, part: Sequence[Behaviour]) -> bool:
    """Every effect of the part holds, and it has at least one that matters
    (a part of grasp, move and release alone is never taken as done)."""
    verdicts = [holds(world, b) for b in part]
    if any(v is False for v in verdicts):
        return False
    return any(v is True and VERB[b.verb].achieves in ("inside", "applied", "on") for v, b in zip(verdicts, part, strict=True))
