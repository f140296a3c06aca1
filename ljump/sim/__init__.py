"""MuJoCo simulation of the humanoid (model loading, scenes, stepping, rendering, metrics).

Submodules import MuJoCo themselves; importing this package does not.
"""
