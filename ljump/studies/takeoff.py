"""Takeoff-angle (paper Fig. 8) and takeoff-velocity (Fig. 9) studies."""
