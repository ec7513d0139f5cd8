"""Property-based: the scheduler's merge never undoes work.  Random runs of
a symbolic robot through toys and breakfast parts, with new sequences
arriving at random moments (restating done, running and pending parts, in
any order): no part is executed twice, no achieved end state is reverted,
and a part once started is finished before anything else starts."""

from __future__ import annotations

from dataclasses import dataclass, field

from hypothesis import given, settings
from hypothesis import strategies as st

from bt_exec.scheduler import TaskScheduler
from core.language import Behaviour, split_parts
from core.progress import part_achieved
from core.world import RobotState, World, WorldObject

TOYS = {"red arc toy": "toy box a", "green arc toy": "toy box b", "blue square toy": "toy box c"}
POURS = {"cereal": "bowl", "milk": "bowl"}


def toy_part(toy: str) -> tuple[Behaviour, ...]:
    return (Behaviour(toy, "grasp", toy), Behaviour(toy, "throw", TOYS[toy]))


def pour_part(x: str) -> tuple[Behaviour, ...]:
    y = POURS[x]
    return (Behaviour(x, "grasp", x), Behaviour(x, "move", y), Behaviour(x, "pour", y), Behaviour(x, "locate", x),
            Behaviour(x, "release", x))


PARTS = [toy_part(t) for t in TOYS] + [pour_part(x) for x in POURS]


@dataclass
class Home:
    """A symbolic robot: what is where, and what it executed."""

    held: str | None = None
    boxed: dict[str, str] = field(default_factory=dict)
    poured: set[str] = field(default_factory=set)
    executed: list[Behaviour] = field(default_factory=list)

    def world(self) -> World:
        objects = [WorldObject(name=b, category="toy box", on="table") for b in sorted(set(TOYS.values()))]
        objects.append(WorldObject(name="bowl", category="bowl", on="table", contains=tuple(sorted(self.poured))))
        for name, category in [*((t, "toy") for t in TOYS), ("cereal", "cereal"), ("milk", "milk")]:
            if self.held == name:
                objects.append(WorldObject(name=name, category=category, hand="right"))
            elif name in self.boxed:
                objects.append(WorldObject(name=name, category=category, **{"in": self.boxed[name]}))
            else:
                objects.append(WorldObject(name=name, category=category, on="table"))
        return World(tables=("table",), robot=RobotState(at="table"), objects=tuple(objects))

    def execute(self, b: Behaviour) -> None:
        if b.verb == "grasp":
            assert self.held is None, f"{b} with {self.held} in the hand"
            assert b.subject not in self.boxed, f"{b}: takes a sorted toy back out of its box"
            self.held = b.subject
        elif b.verb in ("throw", "release"):
            assert self.held == b.subject, f"{b} without holding it"
            self.held = None
            if b.verb == "throw":
                self.boxed[b.subject] = b.object
        elif b.verb == "pour":
            assert self.held == b.subject
            assert b.subject not in self.poured, f"{b}: poured twice"
            self.poured.add(b.subject)
        self.executed.append(b)


arrivals = st.lists(st.tuples(st.integers(0, 30), st.permutations(range(len(PARTS))), st.integers(1, len(PARTS)),
                              st.booleans()), max_size=4)


@settings(max_examples=300, deadline=None)
@given(first=st.permutations(range(len(PARTS))), arrivals=arrivals)
def test_merging_never_undoes_work(first: list[int], arrivals: list[tuple[int, list[int], int, bool]]) -> None:
    home, s = Home(), TaskScheduler(clock=lambda: 0.0)
    s.receive([b for i in first for b in PARTS[i]])
    due = sorted(arrivals, key=lambda a: a[0])
    for step in range(80):
        while due and due[0][0] <= step:
            _, order, n, while_running = due.pop(0)
            world = home.world()
            s.receive([b for i in order[:n] for b in PARTS[i]], running=s.next() if while_running else None,
                      achieved=lambda part, world=world: part_achieved(world, part))
        b = s.next()
        if b is None:
            break
        home.execute(b)
        s.performed(b)
    # every part executed at most once, each started part finished before the next started
    done = split_parts(home.executed)
    assert len(done) == len(set(done)), f"a part ran twice: {home.executed}"
    assert all(part in PARTS for part in done[:-1] if part), f"a part was interleaved: {home.executed}"
    assert home.held is None and s.next() is None
