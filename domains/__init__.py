"""The PDDL domains, shipped as package data (`domains/pddl/*.pddl`) and
read with `importlib.resources`, so an installed wheel finds them."""
