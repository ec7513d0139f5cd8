"""The core layer: what every other package shares, importing nothing of
ours.  The behaviour language (triples and the verb declarations), the
catalogue (the category declarations), the world state, reasons, ground
actions, the ports between the executive and the world, the sim-time job
executor and the one exception root."""
