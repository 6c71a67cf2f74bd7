"""Particle kinds: small integer codes stored as int8 (``kind`` in the output, with flag_values/flag_meanings)."""

FLUID = 0  # water
WALL = 1  # fixed wall particle, in the pressure solve
DUMMY = 2  # fixed particle behind a wall: number density only
TIMBER = 3  # particle of a rigid drift timber (passively moving solid)
INFLOW = 4  # particle of the soluble moving wall (a moving wall until it crosses the inflow line)
REMOVED = 5  # left the domain through the outflow; frozen, out of every kernel
DORMANT = 6  # particle of a supplied timber not yet released (scene.timber_supply); frozen, out of every kernel

NAMES = ("fluid", "wall", "dummy", "timber", "inflow_wall", "removed", "dormant")
