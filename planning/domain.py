"""The PDDL domain, read once with unified-planning and shared read-only.

Parsing costs tens of milliseconds, so `load_domain` caches one `HomeDomain`
per file; problems are clones of its template with objects and facts added
in code (`planning.problem`), never re-parsed.  The shipped domain is
package data of `domains` (`domains/pddl/home.pddl`), found with
`importlib.resources` whether the project is installed or run from a clone.
"""

from __future__ import annotations

import os
import threading
from dataclasses import dataclass
from functools import cache
from importlib.resources import files
from pathlib import Path

from core.catalogue import AFFORDANCES
from core.errors import DomainError
from core.language import VERB_DECLARATIONS

DEFAULT_DOMAIN = Path(str(files("domains").joinpath("pddl", "home.pddl")))
#: unified-planning's environment (expression manager, factory) is shared
#: and not thread-safe; every use of it from bt_exec holds this lock, so the
#: executive's worker threads may plan while the tree checks behaviours.
UP_LOCK = threading.RLock()

#: Every predicate and action the code relies on; checked at load time so a
#: domain edit that drops one fails loudly and once.
REQUIRED_FLUENTS = (
    "robot-at", "hand-free", "holding", "in-hand", "set-down", "near", "at", "origin",
    "in", "contains", "watered", "toasted", "running", "reachable", "blocking", "blocker", "throwable",
    *AFFORDANCES,  # the categories' static predicates (core.catalogue)
)
REQUIRED_ACTIONS = tuple(a for verb in VERB_DECLARATIONS for a in verb.pddl_actions)


@dataclass(frozen=True)
class HomeDomain:
    """The parsed domain: a template problem (no objects) plus what is static."""

    path: Path
    template: object  # unified_planning.model.Problem; typed loosely, UP has no stubs
    #: Predicates that no action changes: their truth is fixed by the world.
    static: frozenset[str]
    #: The template's problem kind (what an engine checks it supports).
    #: Objects and true boolean facts never change it, goals may.
    kind: object = None

    def new_problem(self, name: str) -> object:
        with UP_LOCK:  # clone walks shared expression trees
            problem = self.template.clone()  # type: ignore[attr-defined]
        problem.name = name
        return problem

    def known_kind(self, problem: object) -> object:
        """`problem` (a goal-less clone of the template) answering `kind`
        with the template's: unified-planning walks every action's
        expressions to compute it, twice per `SequentialSimulator`, which
        was most of an internal-simulator check's symbolic cost."""
        if self.kind is None or getattr(problem, "goals", None):
            return problem
        problem.__class__ = _known_kind_class(type(problem))  # type: ignore[arg-type]
        problem._known_kind = self.kind  # type: ignore[attr-defined]
        return problem


@cache
def _known_kind_class(base: type) -> type:
    class KnownKind(base):  # type: ignore[misc]
        @property
        def kind(self) -> object:
            return self._known_kind

    KnownKind.__name__ = KnownKind.__qualname__ = base.__name__  # reads as a Problem in messages
    return KnownKind


def _signature(x: object) -> list[str]:
    """The type names of a fluent's or an action's parameters, in order."""
    params = x.signature if hasattr(x, "signature") else x.parameters  # type: ignore[attr-defined]
    return [str(p.type) for p in params]


def _same_signatures(path: Path, template: object, shipped: object) -> None:
    """Another domain's required predicates and actions take the parameters
    the shipped one's do: the code builds problems and grounds actions with
    those types (a swapped or renamed one would fail deep inside a check)."""
    for kind, names, get in (("predicate", REQUIRED_FLUENTS, "fluent"), ("action", REQUIRED_ACTIONS, "action")):
        for name in names:
            want = _signature(getattr(shipped, get)(name))
            got = _signature(getattr(template, get)(name))
            if got != want:
                raise DomainError(f"{path}: the {kind} '{name}' takes ({', '.join(got)}); expected "
                                  f"({', '.join(want)}), as the shipped domain declares it")


def domain_path() -> Path:
    return Path(os.environ.get("BT_EXEC_DOMAIN", DEFAULT_DOMAIN))


@cache
def load_domain(path: Path | None = None) -> HomeDomain:
    """Read and check the domain at `path` (default: the shipped one) once."""
    path = Path(path) if path is not None else domain_path()
    from unified_planning.io import PDDLReader

    try:
        with UP_LOCK:
            template = PDDLReader().parse_problem(str(path))
    except FileNotFoundError:
        raise DomainError(f"{path}: no such PDDL domain file") from None
    except Exception as exc:  # the reader raises pyparsing and UP errors alike
        raise DomainError(f"{path}: not a readable PDDL domain ({' '.join(str(exc).split())})") from None
    fluents = {f.name for f in template.fluents}
    actions = {a.name for a in template.actions}
    missing = [f for f in REQUIRED_FLUENTS if f not in fluents] + [a for a in REQUIRED_ACTIONS if a not in actions]
    if missing:
        raise DomainError(f"{path}: expected predicates/actions {', '.join(missing)}")
    if path.resolve() != DEFAULT_DOMAIN.resolve():
        _same_signatures(path, template, load_domain(DEFAULT_DOMAIN).template)
    changed = {e.fluent.fluent().name for a in template.actions for e in a.effects}
    with UP_LOCK:
        kind = template.kind
    if kind.has_conditional_effects():
        raise DomainError(f"{path}: expected actions without conditional effects (when): the repair planner "
                          "(pyperplan) takes none")
    return HomeDomain(path=path, template=template, static=frozenset(fluents - changed), kind=kind)
