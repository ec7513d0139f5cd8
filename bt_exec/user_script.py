"""What the simulated user's script in a scenario must be: one hand, acting
on what is there, with verbs it performs, and empty at the end (else the
robot, which waits while the user acts or holds something, waited to the
time limit)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

from core.language import Behaviour, lets_go, unheld_use

if TYPE_CHECKING:
    from bt_exec.scenario import TimelineEvent


def user_hand_problem(timeline: Sequence[TimelineEvent]) -> str | None:
    """Why the simulated user (one hand) could not perform its behaviours,
    or None: each uses an object its hand took up before it, and it takes up
    one object at a time.  The `at:` events are read in time order, a hand
    holding on from one to the next; an `after:` event starts empty-handed.
    (A behaviour it cannot perform paused the robot until the time limit.)"""
    timed = [i for _, i in sorted((e.at, i) for i, e in enumerate(timeline) if e.at is not None)]
    gone: dict[str, int] = {}  # what a timed disturbance has taken away by then: the event that took it
    for i in timed:
        d, e = timeline[i].disturbance, timeline[i]
        if d is not None and d.remove is not None:
            gone[d.remove] = i
        elif d is not None and d.add is not None:
            gone.pop(d.add, None)
        for j, b in enumerate(e.behaviours):
            taken = next((n for n in b.names if n in gone), None)
            if taken is not None:
                return (f"timeline[{i}].user[{j}]: '{b}' acts on '{taken}', which timeline[{gone[taken]}] takes away "
                        f"at {timeline[gone[taken]].at:g} s; expected the user to act on what is there")
    for seq in _user_chains(timeline):
        unheld = unheld_use([b for _, _, b in seq])
        if unheld is not None:
            i, j, _ = seq[unheld[0]]
            return f"timeline[{i}].user[{j}]: {unheld[1]} (the simulated user acts with one hand)"
        problem, _ = _one_hand(seq)
        if problem is not None:
            return problem
    return None


def _user_chains(timeline: Sequence[TimelineEvent]) -> list[list[tuple[int, int, Behaviour]]]:
    """The simulated user's behaviours as its hand goes through them: the
    `at:` events in time order, one chain; each `after:` event its own."""
    timed = [i for _, i in sorted((e.at, i) for i, e in enumerate(timeline) if e.at is not None)]
    chains = [[i for i in timed if timeline[i].user]] + [[i] for i, e in enumerate(timeline) if e.at is None and e.user]
    return [seq for chain in chains if (seq := [(i, j, b) for i in chain for j, b in enumerate(timeline[i].behaviours)])]


def _one_hand(seq: Sequence[tuple[int, int, Behaviour]]) -> tuple[str | None, str | None]:
    """Why one hand could not take up the chain's objects in turn (or None),
    and what it holds at the end."""
    held: str | None = None
    for i, j, b in seq:
        if b.verb == "grasp":
            if held is not None and held != b.subject:
                return (f"timeline[{i}].user[{j}]: '{b}' takes up '{b.subject}' while the simulated user's one "
                        f"hand holds '{held}'; expected '{held}' let go before it"), held
            held = b.subject
        elif lets_go(b) and b.subject == held:
            held = None
    return None, held


def user_script_problem(timeline: Sequence[TimelineEvent]) -> str | None:
    """Why the simulated user would stall the run, or None: a verb it does
    not perform (it stood still, and the robot with it), or a script that
    ends with something in its hand (the robot waits while the user holds
    something, to the time limit)."""
    for seq in _user_chains(timeline):
        odd = next(((i, j, b) for i, j, b in seq if b.verb not in USER_VERBS), None)
        if odd is not None:
            return (f"timeline[{odd[0]}].user[{odd[1]}]: the simulated user cannot '{odd[2].verb}'; expected one of "
                    f"{', '.join(USER_VERBS)}")
        _, held = _one_hand(seq)
        if held is not None:
            i, j, _ = seq[-1]
            return (f"timeline[{i}].user[{j}]: the simulated user ends holding '{held}', and the robot waits while "
                    f"the user holds something; expected it let go (release, throw or put) at the end")
    return None


#: The verbs the simulated user performs (`robot.user`); the robot's own (push, wait, go) it does not.
USER_VERBS = ("grasp", "move", "pour", "sprinkle", "squeeze", "locate", "release", "throw", "put")
