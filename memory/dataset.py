"""The episodic memory's dataset: commands, object lists, plans.

    python -m memory.dataset --out data/ [--seed 0] [--size 50000]

Deterministic from the seed.  Files are tab-separated: command, object list
(comma-separated), the plan's words, the family.  Splits:

- train / test: iid, 45,000 / 5,000 of `size`;
- phrasing: commands from verb phrases and wrappers never used in training;
- combination: object lists holding a pair of objects that training never
  shows together (a few pairs per family, listed in `HELD_OUT_PAIRS`).

Commands are composed: a wrapper (politeness, a question, a bare order)
around a verb phrase that may name the target, then casing and, sometimes, a
typo.  Each family has at least 40 distinct (phrase, wrapper) templates in
training.  A share of object lists gets clutter from other scenarios, drawn
from categories that cannot change the family's plan; in 30 % of the
families the experiments show, objects like those beside the task there (a
bottle, the pepper, a bowl), kept only where the plan stays the same.
"""

from __future__ import annotations

import random
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

from core.catalogue import catalogue, kind_of
from core.cli_types import OneLineParser, int_in, seed_arg
from core.language import Behaviour, sequence_text, split_parts, user_first
from core.paths import writable_folder
from memory.phrases import (
    HELD_OUT_MENTIONS,
    HELD_OUT_PHRASES,
    HELD_OUT_STATEMENT_WRAPPERS,
    HELD_OUT_WRAPPERS,
    MENTIONS,
    PHRASES,
    STATEMENT_WRAPPERS,
    WRAPPERS,
    is_order,
)
from memory.rules import DRINK_ITEMS, FAMILIES, Intent, is_a, plan_for
from memory.splitfiles import read_pairs as read_pairs  # its home was here

CAT = catalogue()
#: Family weights: the paper's five scenarios, then the two experiment families.
#: Tidy has 8, as the five: at 5 it was the weakest family on the test
#: split (0.970) and dropped one of two named objects on random layouts.
WEIGHTS = {"toys": 8, "watering": 8, "toast": 8, "cereal": 8, "drinks": 8, "tidy": 8, "drink on request": 5}

#: The share of toy tables where one colour's box is missing, so its toys
#: stay where they are (the rules skip them): without it only crowding put a
#: toy without its box on a table, and the network threw it into another box.
BOXLESS_SHARE = 0.2

#: The share of toast, cereal and drink-on-request tables without the
#: family's receiver (no toaster, no bowl, no cup), whose plan is empty by
#: the rules: without them every such table in training held its receiver,
#: and the network, asked for cereal beside no bowl, tidied the cereal to
#: the table instead.
NO_RECEIVER_SHARE = 0.08

#: Object pairs training never shows together (the held-out combination split).
HELD_OUT_PAIRS: dict[str, list[tuple[str, str]]] = {
    "toys": [("red triangle toy", "blue arc toy"), ("green cylinder toy", "red square toy")],
    "watering": [("yellow flowerpot", "blue sprinkler"), ("big pot", "brown sprinkler")],
    "toast": [("croissant", "big toaster"), ("bagel", "yellow dish")],
    "cereal": [("chocolate chex cereal", "banana milk"), ("special k cereal", "purple bowl")],
    "drinks": [("kiwi juice", "purple cup"), ("barbecue sauce", "pink bottle")],
    "tidy": [("corn flake cereal", "chocolate milk")],
    "drink on request": [("grape juice", "green cup"), ("sprite", "red cup")],
}
#: Categories whose objects may be added as clutter without changing the plan.
#: Mixed tables (toys beside a breakfast, a tray beside a bowl) are what the
#: paper's experiments show; in user-behaviour mode only the user's part
#: tells such families apart, so the memory must see them.
CLUTTER: dict[str, tuple[str, ...]] = {
    "toys": ("bread", "plate", "cereal", "milk", "shaker", "drink", "pot", "bowl", "place", "sprinkler", "toaster"),
    "watering": ("toy", "toy box", "bread", "cereal", "milk", "shaker", "plate", "bowl", "place", "drink"),
    "toast": ("toy", "toy box", "cereal", "milk", "pot", "shaker", "drink", "bowl", "place", "sprinkler"),
    "cereal": ("toy", "toy box", "bread", "pot", "shaker", "drink", "plate", "place", "toaster", "sprinkler"),
    "drinks": ("toy", "toy box", "bread", "pot", "plate", "cereal", "place", "toaster"),
    "tidy": ("toy", "toy box", "bread", "pot", "plate", "bowl", "toaster", "sprinkler"),
    "drink on request": ("toy", "toy box", "bread", "pot", "plate", "cereal", "toaster", "sprinkler"),
}
#: Share of commands with a mention that leaves the task as it is.
MENTION_SHARE = 0.15
#: Crowded tables: this share of the lists gets `CROWD` more objects from the
#: whole catalogue, each kept only where the plan stays the same (the same
#: category as the task's own objects included: a second bowl after the
#: first, a pot of another colour than the one named).
CROWD_SHARE = 0.3
CROWD = (4, 56)
#: The longest object list the memory takes (`memory.episodic` refuses
#: longer ones); a crowded list never grows past it.
MAX_OBJECTS = 64
#: The experiments' tables: what stood beside the task's own objects there
#: (Experiment 2: a bottle and the pepper beside the breakfast and the tray;
#: Experiment 3: a bowl and the pepper beside the cup and the bottle).  These
#: share categories with what the family's plan takes, so each is kept only
#: where the plan stays as it was.
SCENE_CLUTTER: dict[str, tuple[str, ...]] = {
    "cereal": ("container", "shaker", "place"), "tidy": ("container", "shaker", "bowl"),
    "drink on request": ("shaker", "bowl", "container"), "toast": ("container", "shaker"), "toys": ("container",),
}


@dataclass(frozen=True)
class Pair:
    command: str
    objects: tuple[str, ...]
    plan: tuple[Behaviour, ...]
    family: str

    def line(self) -> str:
        return "\t".join([self.command, ", ".join(self.objects), sequence_text(self.plan), self.family])


def _names(category: str, *, exclude: Sequence[str] = ()) -> list[str]:
    return [n for n in CAT[category] if n not in exclude]


class Generator:
    def __init__(self, seed: int, held_out: str | None = None) -> None:
        """`held_out`: None for train/test pairs, "phrasing" or "combination"."""
        self.rng = random.Random(seed)
        self.held_out = held_out

    # -- commands ----------------------------------------------------------
    def _phrase(self, family: str, want_slot: bool | None = None) -> str:
        pool = HELD_OUT_PHRASES[family] if self.held_out == "phrasing" else PHRASES[family]
        if want_slot is not None:
            pool = [p for p in pool if ("{x}" in p) == want_slot] or pool
        return self.rng.choice(pool)

    def _wrap(self, phrase: str, family: str) -> str:
        held = self.held_out == "phrasing"
        if is_order(phrase):
            wrappers = sorted(HELD_OUT_WRAPPERS) if held else WRAPPERS
        else:
            wrappers = sorted(HELD_OUT_STATEMENT_WRAPPERS) if held else STATEMENT_WRAPPERS
        if family != "tidy" and self.rng.random() < MENTION_SHARE:
            phrase += " " + self.rng.choice(sorted(HELD_OUT_MENTIONS) if held else MENTIONS)
        text = self.rng.choice(wrappers).format(phrase)
        if self.rng.random() < 0.3:
            text += self.rng.choice([" ?", " .", "!", " please", ""])
        return self._noise(text)

    def _noise(self, text: str) -> str:
        r = self.rng.random()
        if r < 0.15:
            text = text.capitalize()
        elif r < 0.2:
            text = text.upper()
        if self.rng.random() < 0.1:
            words = text.split()
            i = self.rng.randrange(len(words))
            w = words[i]
            if len(w) > 3:
                j = self.rng.randrange(1, len(w) - 1)
                words[i] = w[:j] + w[j + 1] + w[j] + w[j + 2:] if self.rng.random() < 0.5 else w[:j] + w[j + 1:]
            text = " ".join(words)
        return text

    # -- object lists ------------------------------------------------------
    def _clutter(self, family: str, objects: list[str]) -> list[str]:
        if self.rng.random() < 0.45:
            for _ in range(self.rng.randint(1, 4)):
                cat = self.rng.choice(CLUTTER[family])
                name = self.rng.choice(CAT[cat])
                if name not in objects and not any(is_a(name, c) for c in _CORE[family]):
                    objects.insert(self.rng.randrange(len(objects) + 1), name)
        if self.rng.random() < 0.25 and "flower" not in objects:
            objects.insert(self.rng.randrange(len(objects) + 1), "flower")
        return objects

    def _scene_clutter(self, family: str, objects: list[str], intent: Intent) -> list[str]:
        if family not in SCENE_CLUTTER or self.rng.random() >= 0.3:
            return objects
        plan = plan_for(family, objects, intent)
        for _ in range(self.rng.randint(1, 2)):
            name = self.rng.choice(CAT[self.rng.choice(SCENE_CLUTTER[family])])
            if name not in objects:
                objects = self._insert_if_same(family, objects, intent, plan, name)
        return objects

    def _insert_if_same(self, family: str, objects: list[str], intent: Intent, plan: list[Behaviour],
                        name: str) -> list[str]:
        """`objects` with `name` at a random place, where the plan stays `plan`."""
        trial = list(objects)
        trial.insert(self.rng.randrange(len(trial) + 1), name)
        return trial if plan_for(family, trial, intent) == plan else objects

    def crowd(self, family: str, objects: Sequence[str], intent: Intent, size: int) -> list[str]:
        """`objects` grown toward `size` with catalogue objects, each kept
        only where the plan stays the same (a few tries per object)."""
        out = list(objects)
        plan = plan_for(family, out, intent)
        size = min(size, MAX_OBJECTS)
        for _ in range(4 * max(0, size - len(out))):
            if len(out) >= size:
                break
            name = self.rng.choice(CAT[self.rng.choice(_CROWD_CATEGORIES)])
            if name not in out and name != "table":
                out = self._insert_if_same(family, out, intent, plan, name)
        return out

    def _sample(self, pool: list[str], k: int) -> list[str]:
        return self.rng.sample(pool, min(k, len(pool)))

    def pair(self, family: str, size: int | None = None) -> Pair:
        """A pair of `family`; with `size`, its list crowded to that many
        objects (or as near as the plan allows)."""
        for _ in range(1000):
            command, objects, intent = getattr(self, "_" + family.replace(" ", "_"))()
            objects = self._scene_clutter(family, self._clutter(family, objects), intent)
            if size is not None:
                objects = self.crowd(family, objects, intent, size)
            elif self.rng.random() < CROWD_SHARE:
                objects = self.crowd(family, objects, intent, len(objects) + self.rng.randint(*CROWD))
            if self._combination_ok(family, objects):
                plan = plan_for(family, objects, intent)
                return Pair(command, tuple(objects), tuple(plan), family)
        raise RuntimeError(f"could not draw a {self.held_out or 'training'} pair for {family}")

    def _combination_ok(self, family: str, objects: list[str]) -> bool:
        has_pair = any(a in objects and b in objects for a, b in HELD_OUT_PAIRS[family])
        return has_pair if self.held_out == "combination" else not has_pair

    def _force_pair(self, family: str, objects: list[str]) -> list[str]:
        """In the combination split, make room for one held-out pair."""
        if self.held_out == "combination":
            a, b = self.rng.choice(HELD_OUT_PAIRS[family])
            for x in (a, b):
                if x not in objects:
                    objects.insert(self.rng.randrange(len(objects) + 1), x)
        return objects

    def _toys(self) -> tuple[str, list[str], Intent]:
        toys = [self.rng.choice(CAT["toy"]) for _ in range(self.rng.randint(1, 5))]  # repeats allowed
        toys = self._force_pair("toys", toys)
        boxes = sorted({{"red": "toy box a", "green": "toy box b", "blue": "toy box c"}[t.split()[0]] for t in toys})
        if self.rng.random() < 0.3:
            boxes = sorted(set(boxes) | set(self._sample(CAT["toy box"], 1)))
        if len(boxes) > 1 and self.rng.random() < BOXLESS_SHARE:  # a colour's box is missing: its toys stay
            boxes.remove(self.rng.choice(boxes))
        objects = toys + boxes
        if self.rng.random() < 0.5:
            self.rng.shuffle(objects)
        return self._wrap(self._phrase("toys"), "toys"), objects, Intent()

    def _watering(self) -> tuple[str, list[str], Intent]:
        pots = self._sample(CAT["pot"], self.rng.randint(1, 4))
        sprinkler = [] if self.rng.random() < 0.05 else [self.rng.choice(CAT["sprinkler"])]
        objects = self._force_pair("watering", pots + sprinkler)
        objects = [o for i, o in enumerate(objects) if not (is_a(o, "sprinkler") and any(
            is_a(p, "sprinkler") for p in objects[:i]))]
        self.rng.shuffle(objects)
        words = sorted({p.split()[0] for p in objects if is_a(p, "pot") and len(p.split()) > 1})
        phrase = self._phrase("watering", want_slot=bool(words) and self.rng.random() < 0.7)
        word = self.rng.choice(words) if "{x}" in phrase else None
        if word is not None and self.rng.random() < (0.6 if _PLURALS & set(phrase.split()) else 0.3):
            # "the small pot" means every small pot: give it a sibling of the other noun
            twins = [f"{word} {n}" for n in ("pot", "flowerpot") if f"{word} {n}" not in objects]
            if twins:
                objects.insert(self.rng.randrange(len(objects) + 1), twins[0])
        return self._wrap(phrase.format(x=word), "watering"), objects, Intent(word=word)

    def _toast(self) -> tuple[str, list[str], Intent]:
        breads = self._sample(CAT["bread"], self.rng.randint(1, 4))
        objects = [*breads] if self.rng.random() < NO_RECEIVER_SHARE else [*breads, self.rng.choice(CAT["toaster"])]
        if self.rng.random() > 0.05:
            objects.append(self.rng.choice(CAT["plate"]))
        objects = self._force_pair("toast", objects)
        objects = _first_only(objects, ("toaster", "plate"))
        self.rng.shuffle(objects)
        named_choices = [b for b in objects if is_a(b, "bread")]
        phrase = self._phrase("toast", want_slot=self.rng.random() < 0.6)
        named = self.rng.choice(named_choices) if "{x}" in phrase else None
        return self._wrap(phrase.format(x=named), "toast"), objects, Intent(named=(named,) if named else ())

    def _cereal(self) -> tuple[str, list[str], Intent]:
        objects = [] if self.rng.random() < NO_RECEIVER_SHARE else [self.rng.choice(CAT["bowl"])]
        if self.rng.random() < 0.85:
            objects.append(self.rng.choice(CAT["cereal"]))
        if self.rng.random() < 0.85:
            objects.append(self.rng.choice(CAT["milk"]))
        if not objects:
            objects = [self.rng.choice(CAT["cereal"])]
        objects = _first_only(self._force_pair("cereal", objects), ("bowl", "cereal", "milk"))
        self.rng.shuffle(objects)
        return self._wrap(self._phrase("cereal"), "cereal"), objects, Intent()

    def _drinks(self) -> tuple[str, list[str], Intent]:
        pool = [n for c in DRINK_ITEMS for n in CAT[c]]
        items = self._sample(pool, self.rng.randint(1, 3))
        containers = [] if self.rng.random() < 0.05 else self._sample(CAT["container"], self.rng.randint(1, 2))
        objects = self._force_pair("drinks", items + containers)
        self.rng.shuffle(objects)
        choices = [o for o in objects if any(is_a(o, c) for c in DRINK_ITEMS)]
        phrase = self._phrase("drinks", want_slot=self.rng.random() < 0.85)
        named = self.rng.choice(choices) if "{x}" in phrase and choices else None
        return self._wrap(phrase.format(x=named), "drinks"), objects, Intent(named=(named,) if named else ())

    def _tidy(self) -> tuple[str, list[str], Intent]:
        xs = self._sample(CAT["cereal"], self.rng.randint(0, 1)) + self._sample(CAT["milk"], self.rng.randint(0, 1))
        xs += self._sample(_TIDY_OTHERS, self.rng.randint(0, 2))
        if self.rng.random() < 0.2:  # a second cereal or milk: "the cereals and the milks"
            xs += self._sample(CAT[self.rng.choice(("cereal", "milk"))], 1)
        if not xs:
            xs = [self.rng.choice(CAT["cereal"])]
        place = "tray" if self.rng.random() < 0.75 else "table"
        objects = self._force_pair("tidy", xs + (["tray"] if place == "tray" or self.rng.random() < 0.3 else []))
        objects = list(dict.fromkeys(objects))
        self.rng.shuffle(objects)
        nameable = [o for o in objects if o != "tray"]
        phrase = self._phrase("tidy", want_slot=self.rng.random() < 0.7)
        if "{x}" in phrase:
            named = tuple(self.rng.sample(nameable, min(len(nameable), self.rng.choice((1, 1, 2, 2, 3)))))
            words = named[0] if len(named) == 1 else ", the ".join(named[:-1]) + " and the " + named[-1]
            return self._wrap(phrase.format(x=words, p=place), "tidy"), objects, Intent(named=named, place=place)
        return self._wrap(phrase.format(p=place), "tidy"), objects, Intent(place=place)

    def _drink_on_request(self) -> tuple[str, list[str], Intent]:
        cup = self.rng.choice([n for n in CAT["container"] if kind_of(n) == "cup"])
        pool = [n for c in ("drink", "sauce", "milk") for n in CAT[c]]
        bottles = [n for n in CAT["container"] if kind_of(n) == "bottle"]
        drinks = self._sample(pool, self.rng.randint(0, 2)) + self._sample(bottles, self.rng.randint(0, 1))
        if not drinks:
            drinks = [self.rng.choice(pool)]
        if self.rng.random() < NO_RECEIVER_SHARE:  # no cup: another container at most, which the rules do not fill
            others = [n for n in CAT["container"] if kind_of(n) not in ("cup", "bottle")]
            objects = self._force_pair("drink on request", [*self._sample(others, self.rng.randint(0, 1)), *drinks])
            objects = [o for o in objects if kind_of(o) != "cup"]
        else:
            objects = self._force_pair("drink on request", [cup, *drinks])
            cups = [o for o in objects if kind_of(o) == "cup"]
            objects = [cups[0]] + [o for o in objects if kind_of(o) != "cup"]
        self.rng.shuffle(objects)
        named = self.rng.choice([o for o in objects if kind_of(o) != "cup"])
        what = self.rng.choice(_BOTTLE_DRINK).format(named) if kind_of(named) == "bottle" else named
        return self._wrap(self._phrase("drink on request").format(x=what), "drink on request"), objects, Intent(named=(named,))


#: What a tidy may name besides the cereal and the milk: anything on the table
#: a hand can lift (a toy too: "put the red arc toy on the tray").
_TIDY_OTHERS = [n for c in ("shaker", "squeezer", "drink", "sauce", "container", "bread", "plate", "toy")
                for n in CAT[c]]
#: How a drink on request names a bottle's drink.
_BOTTLE_DRINK = ("what is in the {}", "whatever is in the {}", "what's in the {}", "the {}'s drink")
_PLURALS = {"pots", "flowerpots", "plants", "ones"}
_CROWD_CATEGORIES = sorted(CAT)
_CORE: dict[str, tuple[str, ...]] = {
    "toys": ("toy", "toy box"), "watering": ("pot", "sprinkler"), "toast": ("bread", "toaster", "plate"),
    "cereal": ("bowl", "cereal", "milk"), "drinks": (*DRINK_ITEMS, "container"),
    "tidy": ("cereal", "milk", "place", "shaker", "drink"), "drink on request": ("container", "drink", "sauce", "milk"),
}


def _first_only(objects: list[str], cats: Sequence[str]) -> list[str]:
    """Keep one object of each category in `cats` (the rules use the first)."""
    seen: set[str] = set()
    out = []
    for o in objects:
        c = next((c for c in cats if is_a(o, c)), None)
        if c is not None and c in seen and c in ("toaster", "plate", "bowl", "cereal", "milk"):
            continue
        if c is not None:
            seen.add(c)
        out.append(o)
    return out


def generate(n: int, seed: int, held_out: str | None = None, size: int | None = None) -> Iterator[Pair]:
    """`n` pairs, families in proportion to `WEIGHTS`, deterministic from
    `seed`; with `size`, every list crowded to `size` objects."""
    gen = Generator(seed, held_out)
    families = [f for f in FAMILIES for _ in range(WEIGHTS[f])]
    for i in range(n):
        yield gen.pair(families[i % len(families)], size)


#: What else a table holds when the user, not a command, starts a drink on
#: request (Experiment 3: the pepper in front of the bottle, a bowl beside the
#: cup), a tidy (Experiment 2: a bottle beside the tray) or a cereal
#: (Experiment 1: three toys and their boxes beside the breakfast).  None of
#: it can be what the plan takes, so the plan stays as it was; the user phase
#: of training sees these lists, the splits do not.  They come as the
#: executive lists them: what the user handled first.
USER_CLUTTER: dict[str, tuple[str, ...]] = {
    "drink on request": ("shaker", "bowl"), "tidy": ("container", "bowl"),
    "cereal": ("toy", "toy", "toy", "toy box", "toy box", "toy box"),
}


def another_drink(name: str, plan: Sequence[Behaviour]) -> bool:
    """Whether a drink on request could have named `name` instead of `plan`'s
    drink: something that pours, or a bottle (as `Generator` names them)."""
    drink = plan[4].subject if len(plan) > 4 else None
    return name != drink and (any(is_a(name, c) for c in ("drink", "sauce", "milk")) or kind_of(name) == "bottle")


def user_mode_pairs(n: int, seed: int) -> list[Pair]:
    """`n` pairs of the `USER_CLUTTER` families with that clutter added.  A
    drink on request keeps only the drink its plan pours, so that what the
    user does with the cup settles the rest, as in Experiment 3 (a bowl and
    the pepper beside the cup and the bottle): other drinks there would
    leave a choice only the unsaid command could make."""
    gen = Generator(seed)
    families = sorted(USER_CLUTTER)
    out = []
    for i in range(n):
        family = families[i % len(families)]
        pair = gen.pair(family)
        while not pair.plan:  # a table without the receiver: nothing for the user to start
            pair = gen.pair(family)
        objects = list(pair.objects)
        for category in USER_CLUTTER[family]:
            name = gen.rng.choice(CAT[category])
            if gen.rng.random() < 0.6 and name not in objects:
                objects.insert(gen.rng.randrange(len(objects) + 1), name)
        if family == "drink on request":
            objects = [o for o in objects if not another_drink(o, pair.plan)]
        out.append(Pair(pair.command, user_first(objects, split_parts(pair.plan)[:1]), pair.plan, family))
    return out


#: The crowded-table splits' list lengths (`crowded20.tsv`, ...).
CROWDED_SIZES = (20, 40, 60)


def write_splits(out: Path, seed: int = 0, size: int = 50_000, held_out_size: int = 2_000) -> dict[str, int]:
    out.mkdir(parents=True, exist_ok=True)
    pairs = list(generate(size, seed))
    random.Random(seed).shuffle(pairs)
    n_test = size // 10
    splits = {"train": pairs[n_test:], "test": pairs[:n_test],
              "phrasing": list(generate(held_out_size, seed + 1, "phrasing")),
              "combination": list(generate(held_out_size, seed + 2, "combination"))}
    for i, n in enumerate(CROWDED_SIZES):
        splits[f"crowded{n}"] = list(generate(held_out_size // 2, seed + 3 + i, size=n))
    for name, ps in splits.items():
        (out / f"{name}.tsv").write_text("".join(p.line() + "\n" for p in ps), encoding="utf-8")
    return {k: len(v) for k, v in splits.items()}


def main(argv: Sequence[str] | None = None) -> int:
    ap = OneLineParser(prog="bt-exec memory generate", description="Generate the episodic memory's dataset.")
    ap.add_argument("--out", type=Path, default=Path("data"))
    ap.add_argument("--seed", type=seed_arg, default=0)
    ap.add_argument("--size", type=int_in(10, 10_000_000), default=50_000)
    ap.add_argument("--held-out-size", type=int_in(1, 1_000_000), default=2_000)
    args = ap.parse_args(argv)
    writable_folder(args.out, "--out")
    counts = write_splits(args.out, args.seed, args.size, args.held_out_size)
    print(", ".join(f"{k}: {v}" for k, v in counts.items()), f"-> {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
