"""Knot and hitch identification from a rope polyline. Pure numpy: no mujoco, no gymnasium."""
