from __future__ import annotations

from bt_exec.scheduler import EventKind, TaskScheduler, split_parts
from core.language import parse_sequence

NAMES = ["cereal box", "milk carton", "bowl", "red arc toy", "toy box a", "pepper", "bread", "bagel", "toaster",
         "plate"]
CEREAL = parse_sequence("cereal box grasp cereal box cereal box move bowl cereal box pour bowl "
                        "cereal box locate cereal box cereal box release cereal box", NAMES)
MILK = parse_sequence("milk carton grasp milk carton milk carton move bowl milk carton pour bowl "
                      "milk carton locate milk carton milk carton release milk carton", NAMES)
TOY = parse_sequence("red arc toy grasp red arc toy red arc toy throw toy box a", NAMES)


def test_performed_behaviour_is_removed() -> None:
    s = TaskScheduler(clock=lambda: 1.0)
    s.receive(TOY)
    assert s.performed(TOY[0])
    assert s.sequence == tuple(TOY[1:])
    assert not s.performed(("bowl", "grasp", "bowl"))


def test_newest_sequence_goes_in_front() -> None:
    s = TaskScheduler()
    s.receive(TOY)
    s.receive(MILK, source="user")
    assert s.sequence == tuple(MILK + TOY)
    assert s.next() == MILK[0]


def test_repair_goes_before_the_failed_behaviour() -> None:
    s = TaskScheduler()
    s.receive(MILK)
    aside = parse_sequence("pepper grasp pepper pepper move table pepper locate table pepper release pepper", NAMES)
    s.insert_repair(MILK[0], aside)
    assert s.sequence == tuple(aside + MILK)


def test_repair_steps_for_an_object_taken_away_are_dropped_and_the_task_kept() -> None:
    """The pepper the repair was setting aside is gone: its steps are moot,
    the milk's grasp comes first again.  The task's own steps that name a
    gone object stay (they are what was asked for)."""
    s = TaskScheduler()
    s.receive(MILK)
    aside = parse_sequence("pepper grasp pepper pepper move table pepper locate table pepper release pepper", NAMES)
    s.insert_repair(MILK[0], aside)
    assert s.performed(aside[0]) and s.drop_gone("pepper") == tuple(aside[1:])
    assert s.sequence == tuple(MILK) and s.events[-1].kind is EventKind.DROPPED and "gone" in s.events[-1].detail
    assert s.drop_gone("milk carton") == () and s.sequence == tuple(MILK)


def test_failed_repair_clears_and_stops() -> None:
    s = TaskScheduler()
    s.receive(MILK + TOY)
    s.repair_failed(MILK[0], "no plan")
    assert s.next() is None and s.stopped and len(s) == 0
    s.receive(TOY)
    assert not s.stopped


def test_duplicate_parts_are_dropped_from_what_was_pending() -> None:
    s = TaskScheduler()
    s.receive(CEREAL + MILK + TOY)
    s.receive(MILK)
    assert s.sequence == tuple(MILK + CEREAL + TOY)


def test_repeated_steps_of_different_parts_are_kept() -> None:
    toast = "{b} grasp {b} {b} locate toaster {b} put toaster button push button toaster wait toaster " \
            "{b} grasp {b} {b} locate plate {b} release {b}"
    s = TaskScheduler()
    s.receive(parse_sequence(toast.format(b="bread"), NAMES))
    s.receive(parse_sequence(toast.format(b="bagel"), NAMES))
    assert sum(1 for b in s.sequence if b.verb == "push") == 2


def test_parts_split_after_release_and_throw() -> None:
    assert [len(p) for p in split_parts(CEREAL + TOY + MILK[:2])] == [5, 2, 2]


def test_every_change_is_an_event() -> None:
    t = iter(range(10))
    s = TaskScheduler(clock=lambda: float(next(t)))
    s.receive(TOY)
    s.performed(TOY[0])
    s.insert_repair(TOY[1], [("red arc toy", "grasp", "red arc toy")])
    kinds = [e.kind for e in s.events]
    assert kinds == [EventKind.RECEIVED, EventKind.PERFORMED, EventKind.REPAIR_INSERTED]
    assert [e.time for e in s.events] == [0.0, 1.0, 2.0]
    assert s.events[1].before == tuple(TOY) and s.events[1].after == (TOY[1],)
    assert s.events[0].to_dict()["after"][0] == list(TOY[0])


# -- never undoing work ------------------------------------------------------------
GREEN = parse_sequence("green arc toy grasp green arc toy green arc toy throw toy box b", ["green arc toy", "toy box b"])


def test_the_running_behaviours_part_keeps_its_place() -> None:
    s = TaskScheduler()
    s.receive(TOY + GREEN)
    s.receive(MILK, running=TOY[0])
    assert s.sequence == tuple(TOY + MILK + GREEN)


def test_a_part_in_progress_keeps_its_place_and_is_not_restated() -> None:
    s = TaskScheduler()
    s.receive(TOY + GREEN)
    s.performed(TOY[0])  # the toy is in the hand
    s.receive(TOY + MILK)  # a second command restates the toys
    assert s.sequence == (TOY[1], *MILK, *GREEN)
    assert s.events[-1].kind is EventKind.DROPPED and "in progress" in s.events[-1].detail


def test_achieved_parts_are_dropped_and_logged() -> None:
    s = TaskScheduler()
    s.receive(CEREAL + MILK, achieved=lambda part: part == tuple(CEREAL))
    assert s.sequence == tuple(MILK)
    assert [e.kind for e in s.events] == [EventKind.RECEIVED, EventKind.DROPPED]
    assert "already done" in s.events[-1].detail
