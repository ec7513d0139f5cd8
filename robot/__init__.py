"""The robot's body in PyBullet: world, arms, perception, motion planning.

It produces `bt_exec.world.World` and implements
`bt_exec.internal_sim.GeometricCheck`; until it lands, the executive runs on
the symbolic check alone.
"""
