"""Random layouts of a scenario family: every object on a table moved by up
to `radius` in the table's plane (what stands on or in it moves along), the
layout accepted only when the robot's own scene builds it (no overlaps,
nothing off its table) and the timeline's faults still fit.  Layout `i` of a
scenario is the same on every machine (seeded by the scenario's name and
`i`), so a batch's runs can be repeated one by one."""

from __future__ import annotations

import math
import random
import zlib
from typing import Any

from bt_exec.scenario import Scenario
from core.errors import InputError

#: How far each object moves by default (issue 14: the experiments with every object moved by 3 cm).
RADIUS = 0.03
TRIES = 40


def offsets(scenario: Scenario, rng: random.Random, radius: float) -> dict[str, tuple[float, float]]:
    """A shift for every object that stands on a table; objects on or in another take their support's shift."""
    objects = {o.name: o for o in scenario.world.objects}
    tables = set(scenario.world.tables)
    shift: dict[str, tuple[float, float]] = {}
    for o in scenario.world.objects:
        if o.on in tables and o.position is not None:
            r, a = radius * math.sqrt(rng.random()), rng.uniform(0, 2 * math.pi)
            shift[o.name] = (r * math.cos(a), r * math.sin(a))

    def support_shift(name: str, depth: int = 0) -> tuple[float, float]:
        o = objects[name]
        if name in shift or depth > len(objects):
            return shift.get(name, (0.0, 0.0))
        below = o.on if o.on in objects else o.in_
        return support_shift(below, depth + 1) if below in objects else (0.0, 0.0)

    for o in scenario.world.objects:
        if o.name not in shift and o.position is not None and o.hand is None:
            s = support_shift(o.name)
            if s != (0.0, 0.0):
                shift[o.name] = s
    return shift


def layout(scenario: Scenario, index: int, *, radius: float = RADIUS, source: str = "<scenario>",
           check: Any = None) -> Scenario:
    """Layout `index` of `scenario` (0 or more).  `check(scenario)` raises
    `InputError` for a layout the robot cannot build (default: the robot's
    scene, `bt_exec.api.check_scenario`); the first of `TRIES` draws that
    passes is returned."""
    if isinstance(index, bool) or not isinstance(index, int) or index < 0:
        raise InputError(source, "layout", f"expected a layout number of 0 or more, got {index!r}")
    if not 0 < radius <= 0.2:
        raise InputError(source, "radius", f"expected a shift of more than 0 and at most 0.2 m, got {radius!r}")
    if check is None:
        from bt_exec.api import check_scenario as check
    seed = zlib.crc32(f"{scenario.name}/{index}".encode())
    last = ""
    for attempt in range(TRIES):
        rng = random.Random(seed * 1000 + attempt)
        shift = offsets(scenario, rng, radius)
        data = scenario.model_dump(by_alias=True, exclude_defaults=True)
        for obj in data["world"]["objects"]:
            dx, dy = shift.get(obj["name"], (0.0, 0.0))
            if "position" in obj and (dx or dy):
                x, y, z = obj["position"]
                obj["position"] = (round(x + dx, 4), round(y + dy, 4), z)
        candidate = Scenario.model_validate(data)
        try:
            check(candidate)
        except InputError as exc:
            last = str(exc)
            continue
        return candidate
    raise InputError(source, "layout", f"no layout {index} within {radius} m builds in {TRIES} draws (last: {last})")
