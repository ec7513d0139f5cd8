"""Symbolic planning: the PDDL domain, problems from world states, engines, repair."""
