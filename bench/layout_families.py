"""The random layouts of `bench/layouts.py`: for each task family (the
memory's seven and the user-behaviour variants of Experiments 1-3), layout
i is drawn from `random.Random(crc32("f/i") * 1000 + attempt)`, the same on
every machine.  A draw stands the family's objects (2-5 toys, 1-4 pots,
...) and 0-3 of unrelated clutter (`memory.dataset.CLUTTER`: what cannot
change the family's plan) `GAP` apart where both arms reach from the stand
pose (`robot.skills.REACH_X`; boxes and appliances just beyond, as the
shipped scenarios have them), sometimes with a second table.  It counts
when `check_scenario` builds it with nothing out of reach; else the next
attempt is drawn.  The expectations are the task's end state: each toy in
its box, the pots named watered and no other, the bread toasted on the
plate, ...
"""

from __future__ import annotations

import contextlib
import random
import sys
import zlib
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from bt_exec.api import check_scenario  # noqa: E402
from bt_exec.scenario import Scenario  # noqa: E402
from core.catalogue import catalogue, categories_of, category, kind_of  # noqa: E402
from core.errors import InputError  # noqa: E402
from memory.dataset import CLUTTER  # noqa: E402
from memory.rules import Intent  # noqa: E402
from robot.skills import REACH_X  # noqa: E402  (from the stand pose: the layouts ask no base move)
from robot.tables import TABLE_TOP  # noqa: E402

TRIES, SPOT_TRIES = 200, 200  # draws per layout, spots per object
GAP = 0.05  # metres between two footprints: room for a hand
CAT = catalogue()
#: (x range, largest |y|) in the table's frame: what the hands take within
#: reach; boxes and appliances a little beyond (the hand goes above them);
#: the tray and plates with their footprint on the table.
GRASPABLE = ((REACH_X[0], REACH_X[1] - 0.02), 0.42)
REGION: dict[str, tuple[tuple[float, float], float]] = {
    "toy box": ((REACH_X[1] - 0.02, REACH_X[1] + 0.04), 0.45), "toaster": ((0.53, 0.60), 0.34),
    "place": ((0.52, 0.58), 0.36), "plate": ((0.48, 0.58), 0.40), "pot": ((0.47, REACH_X[1]), 0.40)}
BOX = {"red": "toy box a", "green": "toy box b", "blue": "toy box c"}
CUPS = [n for n in CAT["container"] if kind_of(n) == "cup"]
BOTTLES = [n for n in CAT["container"] if kind_of(n) == "bottle"]
SAY = {
    "toys": ("Arrange toys", "Could you tidy up the toys into their boxes, please?", "sort those toys out",
             "put my toys in the boxes"),
    "water one": ("water the {x} pot", "please give the {x} pot some water", "watering my {x} flowerpot"),
    "water all": ("water the plants", "water each of the plants"),
    "toast": ("could you toast the {x} ?", "toast the {x}", "i'd like a toasted {x}"),
    "cereal": ("Make me a cereal", "please give me something to eat with milk", "pour me a bowl of cereal"),
    "drinks": ("I am thirsty, pour me some {x}", "can you give me {x}", "i want some {x}"),
    "tidy": ("Put the {x} on the tray", "Arrange the {x} to the tray", "Put the {x} and the {y} on the tray"),
    "drink on request": ("Bring me a cup of {x}", "i'd like a cup of {x}", "can i have a cup of {x}")}
#: Clutter beside two tasks (Experiments 1 and 2): what changes neither plan.
EXP1_CLUTTER = tuple(c for c in CLUTTER["toys"] if c in CLUTTER["cereal"])
EXP2_CLUTTER = tuple(c for c in CLUTTER["cereal"] if c in CLUTTER["tidy"])
#: Beside Experiment 3's cup: nothing else that pours, or what the user began would not settle the drink.
EXP3_CLUTTER = ("toy", "toy box", "bread", "pot", "plate", "toaster")


@dataclass(frozen=True)
class Query:
    """An answer of the memory the layout relies on: `command` or
    `intention`, and the contract's family and intent (`memory.rules`)."""

    source: str
    family: str
    intent: Intent = field(default_factory=Intent)


@dataclass(frozen=True)
class Layout:
    family: str
    index: int
    scenario: Scenario
    queries: tuple[Query, ...]


class _Full(Exception):
    """No free spot for an object: the attempt is drawn again."""


@dataclass
class Draft:
    """A layout being drawn: its objects (kept `GAP` apart on their table),
    timeline, expectations and the memory's answers it relies on."""

    rng: random.Random
    tables: int = 1
    objects: list[dict[str, Any]] = field(default_factory=list)
    timeline: list[dict[str, Any]] = field(default_factory=list)
    end: list[str] = field(default_factory=list)
    run: dict[str, Any] = field(default_factory=dict)
    queries: list[Query] = field(default_factory=list)
    time_limit: float = 150.0
    taken: set[str] = field(default_factory=lambda: {"table", "tray"})  # a tray only where the task uses it

    def __post_init__(self) -> None:
        self.home = "table" if self.tables == 1 else self.rng.choice(("kitchen table", "dining table"))
        self.side = "side table"

    def pick(self, cat: str, k: int = 1, among: list[str] | None = None) -> list[str]:
        chosen = self.rng.sample([n for n in (among or CAT[cat]) if n not in self.taken], k)
        self.taken.update(chosen)
        return chosen

    def put(self, name: str, cat: str, table: str | None = None, at: tuple[float, float] | None = None) -> tuple[float, float]:
        """Stand `name` on `table` (default: the robot's) at `at`, or at a free spot of its region."""
        table, shape = table or self.home, category(cat).shape_of(name)
        assert shape is not None, cat
        (x0, x1), ymax = REGION.get(cat, GRASPABLE)
        for _ in range(SPOT_TRIES if at is None else 1):
            x, y = at or (self.rng.uniform(x0, x1), self.rng.uniform(-ymax, ymax))
            if all(o["on"] != table or _apart((x, y), shape.half, o) for o in self.objects):
                self.taken.add(name)
                self.objects.append({"name": name, "category": cat, "on": table, "_half": shape.half,
                                     "position": [round(x, 3), round(y, 3), round(TABLE_TOP + shape.half[2], 3)]})
                return x, y
        raise _Full(f"no free spot for '{name}' on {table}")

    def in_front_of(self, x: float, y: float) -> tuple[float, float]:
        """A spot nearer the robot than (x, y): what stands there is in a hand's way."""
        return max(REACH_X[0], x - self.rng.uniform(0.11, 0.13)), y + self.rng.uniform(-0.02, 0.02)

    def away(self) -> str:
        """Where the object a command names stands: sometimes the second table."""
        return self.side if self.tables == 2 and self.rng.random() < 0.5 else self.home

    def clutter(self, cats: tuple[str, ...], k: int, table: str | None = None) -> None:
        """`k` unrelated objects, each of a name whose every category is in `cats` (fewer on a full table)."""
        pool = sorted({(n, c) for c in cats for n in CAT[c] if n not in self.taken and set(categories_of(n)) <= set(cats)})
        for name, cat in self.rng.sample(pool, min(k, len(pool))):
            if name not in self.taken:
                with contextlib.suppress(_Full):
                    self.put(name, cat, table)

    def say(self, text: str, family: str, intent: Intent | None = None) -> None:
        self.timeline.append({"at": 0.5, "command": text})
        self.queries.append(Query("command", family, intent or Intent()))

    def user(self, when: dict[str, Any], behaviours: list[str], family: str, intent: Intent | None = None) -> None:
        self.timeline.append({**when, "user": behaviours})
        self.run |= {"paused": True, "user": behaviours}
        self.queries.append(Query("intention", family, intent or Intent()))

    def scenario(self, family: str, index: int) -> Scenario:
        self.rng.shuffle(self.objects)  # the memory's object list comes in any order
        return Scenario.model_validate({
            "name": f"random layout {family} {index}", "description": f"bench/layouts.py --family {family} --index {index}",
            "world": {"tables": [self.home, self.side][:self.tables], "robot": {"at": self.home},
                      "objects": [{k: v for k, v in o.items() if k != "_half"} for o in self.objects]},
            "timeline": self.timeline, "time_limit": self.time_limit,
            "expect": {"end": [*self.end, "hands empty", "nothing on the floor"], "run": self.run}})


def _apart(xy: tuple[float, float], half: tuple[float, float, float], other: dict[str, Any]) -> bool:
    (ox, oy, _), oh = other["position"], other["_half"]
    return bool(max(abs(xy[0] - ox) - half[0] - oh[0], abs(xy[1] - oy) - half[1] - oh[1]) >= GAP)


# -- the families --------------------------------------------------------------
def toys(d: Draft, k: tuple[int, int] = (2, 5), clutter: tuple[str, ...] = CLUTTER["toys"]) -> None:
    names = d.pick("toy", d.rng.randint(*k))
    for colour, box in BOX.items():
        if any(t.startswith(colour) for t in names) or d.rng.random() < 0.3:
            d.put(box, "toy box")
    for t in names:
        d.put(t, "toy")
    d.clutter(clutter, d.rng.randint(0, 3))
    d.say(d.rng.choice(SAY["toys"]), "toys")
    d.end += [f"in({t}, {BOX[t.split()[0]]})" for t in names]
    d.time_limit = 60 + 25 * len(names)


def watering(d: Draft) -> None:
    words = d.rng.sample(sorted({n.split()[0] for n in CAT["pot"] if " " in n}), d.rng.randint(1, 4))
    pots = [f"{w} {d.rng.choice(('pot', 'flowerpot'))}" for w in words]
    (sprinkler,) = d.pick("sprinkler", among=[n for n in CAT["sprinkler"] if " " in n])
    for name in pots:
        d.put(name, "pot")
    d.put(sprinkler, "sprinkler")
    d.clutter(CLUTTER["watering"], d.rng.randint(0, 3))
    word = d.rng.choice(words) if d.rng.random() < 0.7 else None
    d.say(d.rng.choice(SAY["water one"]).format(x=word) if word else d.rng.choice(SAY["water all"]), "watering",
          Intent(word=word))
    targets = [p for p in pots if word in (None, p.split()[0])]
    d.end += [f"{'' if p in targets else 'not '}watered({p})" for p in pots] + [f"on({sprinkler}, {d.home})"]
    d.time_limit = 60 + 20 * len(targets)


def toast(d: Draft) -> None:
    breads = d.pick("bread", d.rng.randint(1, 3), among=[n for n in CAT["bread"] if n != "bread"])
    (toaster,), (plate,) = d.pick("toaster"), d.pick("plate")
    d.put(toaster, "toaster")
    d.put(plate, "plate")
    for b in breads:
        d.put(b, "bread")
    d.clutter(CLUTTER["toast"], d.rng.randint(0, 3))
    bread = d.rng.choice(breads)
    d.say(d.rng.choice(SAY["toast"]).format(x=bread), "toast", Intent(named=(bread,)))
    d.end += [f"toasted({bread})", f"on({bread}, {plate})"]
    d.end += [e for b in breads if b != bread for e in (f"not toasted({b})", f"on({b}, {d.home})")]


def _breakfast(d: Draft) -> tuple[str, str, str]:
    """A bowl, a cereal and a milk at the robot's table."""
    (bowl,), (cereal,), (milk,) = d.pick("bowl"), d.pick("cereal"), d.pick("milk")
    for name, cat in ((bowl, "bowl"), (cereal, "cereal"), (milk, "milk")):
        d.put(name, cat)
    return bowl, cereal, milk


def cereal(d: Draft) -> None:
    bowl, c, m = _breakfast(d)
    d.clutter(CLUTTER["cereal"], d.rng.randint(0, 3))
    d.say(d.rng.choice(SAY["cereal"]), "cereal")
    d.end += [f"contains({bowl}, {c})", f"contains({bowl}, {m})", f"on({c}, {d.home})", f"on({m}, {d.home})"]


def pour(d: Draft, family: str) -> None:
    """Drinks and drink on request: a cup and 1-3 drinks, the one named sometimes at the second table."""
    (cup,), names = d.pick("container", among=CUPS), d.pick("drink", d.rng.randint(1, 3))
    drink, there = d.rng.choice(names), d.away()
    d.put(cup, "container")
    for n in names:
        d.put(n, "drink", there if n == drink else None)
    d.clutter(CLUTTER[family], d.rng.randint(0, 3))
    d.say(d.rng.choice(SAY[family]).format(x=drink), family, Intent(named=(drink,)))
    d.end += [f"contains({cup}, {drink})", f"on({drink}, {there})", f"on({cup}, {d.home})"]
    d.end += [f"not contains({cup}, {n})" for n in names if n != drink]
    d.time_limit = 150 + 60 * (there != d.home)


def tidy(d: Draft) -> None:
    d.put("tray", "place")
    named = [d.pick(cat)[0] for cat in d.rng.sample(("cereal", "milk", "drink"), d.rng.randint(1, 2))]
    away = d.away() != d.home
    for i, n in enumerate(named):
        d.put(n, categories_of(n)[0], d.side if away and i == 0 else None)
    d.clutter(CLUTTER["tidy"], d.rng.randint(0, 3))
    say = d.rng.choice(SAY["tidy"][:2]) if len(named) == 1 else SAY["tidy"][2]
    d.say(say.format(x=named[0], y=named[-1]), "tidy", Intent(named=tuple(named), place="tray"))
    d.end += [f"on({n}, tray)" for n in named] + [f"robot at({d.home})"] * (d.tables == 2)
    d.time_limit = 60 + 45 * len(named) + 60 * away


def experiment1(d: Draft) -> None:
    """Toys by command; the user makes a cereal meanwhile, and the robot adds the milk."""
    toys(d, (2, 4), EXP1_CLUTTER)
    bowl, c, m = _breakfast(d)
    user = [f"{c} grasp {c}", f"{c} move {bowl}", f"{c} pour {bowl}", f"{c} locate {c}", f"{c} release {c}"]
    d.user({"at": round(d.rng.uniform(4.0, 10.0), 1)}, user, "cereal")
    d.end += [f"contains({bowl}, {c})", f"contains({bowl}, {m})"]
    d.time_limit = 100 + 30 * sum(e.startswith("in(") for e in d.end)


def experiment2(d: Draft) -> None:
    """A cereal by command, the pepper often in front of the milk; the user
    then puts the cereal on the tray, and the robot the milk."""
    d.put("tray", "place")
    (bowl,), (c,), (m,) = d.pick("bowl"), d.pick("cereal"), d.pick("milk")
    mx, my = d.put(m, "milk", at=(d.rng.uniform(0.58, REACH_X[1]), d.rng.uniform(-0.35, 0.35)))
    d.put("pepper", "shaker", at=d.in_front_of(mx, my) if d.rng.random() < 0.5 else None)
    d.put(bowl, "bowl")
    d.put(c, "cereal")
    if d.rng.random() < 0.5:
        d.put(d.pick("container", among=BOTTLES)[0], "container")
    d.clutter(EXP2_CLUTTER, d.rng.randint(0, 2))
    d.say("Make me a cereal", "cereal")
    user = [f"{c} grasp {c}", f"{c} move tray", f"{c} locate tray", f"{c} release {c}"]
    d.user({"after": {"finished": f"{m} release {m}"}, "delay": 1.0}, user, "tidy", Intent(place="tray"))
    d.end += [f"contains({bowl}, {c})", f"contains({bowl}, {m})", f"on({c}, tray)", f"on({m}, tray)"]
    d.time_limit = 260


def experiment3(d: Draft) -> None:
    """The user puts a cup in front of the robot; the bottle is at the side table, often behind the pepper."""
    (cup,), (bottle,) = d.pick("container", among=CUPS), d.pick("container", among=BOTTLES)
    d.put(cup, "container")
    d.put(d.pick("bowl")[0], "bowl")
    bx, by = d.put(bottle, "container", d.side, at=(d.rng.uniform(0.56, REACH_X[1]), d.rng.uniform(-0.35, 0.35)))
    d.put("pepper", "shaker", d.side, at=d.in_front_of(bx, by) if d.rng.random() < 0.6 else None)
    d.clutter(EXP3_CLUTTER, d.rng.randint(0, 2))
    d.clutter(EXP3_CLUTTER, d.rng.randint(0, 1), d.side)
    user = [f"{cup} grasp {cup}", f"{cup} move table", f"{cup} locate table", f"{cup} release {cup}"]
    d.user({"at": 1.0}, user, "drink on request", Intent(named=(bottle,)))
    d.end += [f"contains({cup}, {bottle})", f"on({cup}, {d.home})", f"on({bottle}, {d.side})"]
    d.time_limit = 240


FAMILIES: dict[str, Callable[[Draft], None]] = {
    "toys": toys, "watering": watering, "toast": toast, "cereal": cereal, "drinks": lambda d: pour(d, "drinks"),
    "tidy": tidy, "drink_on_request": lambda d: pour(d, "drink on request"), "experiment1": experiment1,
    "experiment2": experiment2, "experiment3": experiment3}
#: What a second table holds where the family's own objects stand at the robot's.
SIDE_CLUTTER = {f: CLUTTER[f.replace("_", " ")] for f in FAMILIES if f.replace("_", " ") in CLUTTER} | {
    "experiment1": EXP1_CLUTTER, "experiment2": EXP2_CLUTTER}


def draw(family: str, index: int, check: Callable[[Scenario], Any] = check_scenario) -> Layout:
    """Layout `index` of `family`: the first attempt that `check` (the robot's own scene) passes with nothing out of reach."""
    if family not in FAMILIES:
        raise InputError("--family", "", f"expected one of {', '.join(FAMILIES)}, got {family!r}")
    seed, last = zlib.crc32(f"{family}/{index}".encode()), ""
    for attempt in range(TRIES):
        rng = random.Random(seed * 1000 + attempt)
        d = Draft(rng, 2 if family == "experiment3" or rng.random() < 0.25 else 1)
        try:
            FAMILIES[family](d)
            if d.tables == 2 and family in SIDE_CLUTTER:
                d.clutter(SIDE_CLUTTER[family], rng.randint(1, 2), d.side)
            scenario = d.scenario(family, index)
            far = getattr(check(scenario), "out_of_reach", None)
        except (_Full, InputError) as exc:
            last = str(exc)
            continue
        if not far:
            return Layout(family, index, scenario, tuple(d.queries))
        last = far[0]
    raise InputError(f"layout {family} {index}", "", f"no valid layout in {TRIES} draws (last: {last})")


class _Dumper(yaml.SafeDumper):
    """As the shipped scenario files read: an object a line, coordinates and short lists inline."""


def _flat(value: Any) -> bool:
    return not isinstance(value, dict | list) or (isinstance(value, list) and len(str(value)) <= 60
                                                 and all(not isinstance(v, dict | list) for v in value))


_Dumper.add_representer(list, lambda d, v: d.represent_sequence("tag:yaml.org,2002:seq", v, flow_style=_flat(v)))
_Dumper.add_representer(dict, lambda d, v: d.represent_mapping("tag:yaml.org,2002:map", v,
                                                               flow_style=all(map(_flat, v.values()))))


def write(layout: Layout, path: Path) -> None:
    """The layout as a scenario file `bt-exec run` takes."""
    data = layout.scenario.model_dump(mode="json", by_alias=True, exclude_defaults=True)
    path.write_text(f"# {rerun(layout.family, layout.index, path)}\n"
                    + yaml.dump(data, Dumper=_Dumper, sort_keys=False, width=130), encoding="utf-8")


def rerun(family: str, index: int | str, path: Path | str | None = None) -> str:
    """The command lines that rerun one layout alone, as a scenario file."""
    path = path or f"/tmp/{family}_{index}.yaml"
    return f"python bench/layouts.py --family {family} --index {index} --write {path} && bt-exec run {path}"


