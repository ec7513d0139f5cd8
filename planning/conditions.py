"""Preconditions of a grounded action as plain literals, and what they say.

The internal simulator uses them to explain a failed check; the repair
planner uses them as its goal.  Quantifiers are expanded over the problem's
objects with unified-planning's own quantifier remover, so the literals are
exactly what the planners see.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from core.actions import GroundAction
from planning.problem import BuiltProblem


@dataclass(frozen=True)
class Literal:
    """`fluent(args)` (world names) that must be `positive`ly true or false."""

    fluent: str
    args: tuple[str, ...]
    positive: bool
    node: Any  # the UP expression of the literal

    def __str__(self) -> str:
        text = f"{self.fluent}({', '.join(self.args)})"
        return text if self.positive else f"not {text}"


def action_instance(built: BuiltProblem, ga: GroundAction) -> Any:
    from unified_planning.plans import ActionInstance

    return ActionInstance(built.problem.action(ga.action), tuple(built.obj(a) for a in ga.args))


def precondition_literals(built: BuiltProblem, ga: GroundAction) -> list[Literal]:
    """The action's preconditions, grounded and flattened to literals."""
    from unified_planning.model.walkers import ExpressionQuantifiersRemover

    problem = built.problem
    action = problem.action(ga.action)
    em = problem.environment.expression_manager
    binding = {em.ParameterExp(p): em.ObjectExp(built.obj(a)) for p, a in zip(action.parameters, ga.args, strict=True)}
    remover = ExpressionQuantifiersRemover(problem.environment)
    out: list[Literal] = []
    for pre in action.preconditions:
        expanded = remover.remove_quantifiers(pre.substitute(binding), problem).simplify()
        out.extend(_literals(built, expanded))
    return out


def holds(built: BuiltProblem, lit: Literal) -> bool:
    """Whether the literal holds in the problem's initial state."""
    fact = lit.node if lit.positive else lit.node.arg(0)
    value = bool(built.problem.initial_value(fact).bool_constant_value())
    return value == lit.positive


def _literals(built: BuiltProblem, node: Any) -> list[Literal]:
    if node.is_and():
        return [lit for arg in node.args for lit in _literals(built, arg)]
    if node.is_bool_constant():
        return []
    positive = not node.is_not()
    fact = node if positive else node.arg(0)
    if not fact.is_fluent_exp():
        raise ValueError(f"precondition {node} is not a literal; the domain must keep to and/not/forall")
    args = tuple(built.world_name(a.object().name) for a in fact.args)
    return [Literal(fact.fluent().name, args, positive, node)]
