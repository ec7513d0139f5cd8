"""Symbolic planning over the PDDL domain (domains/pddl/home.pddl) with
unified-planning: problems built from a world, grounding behaviours to
actions, the internal simulator's check and the FF-style repair planner."""
