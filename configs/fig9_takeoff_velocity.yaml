# Paper Fig. 9: maximal takeoff speed |v_LO| against a fixed takeoff-velocity angle gamma_LO at
# 4 and 6 m/s approaches, with contours of the flight-span estimate (2/g) v_x v_z and the
# span-optimal takeoff state of each speed.
# Run: ljump sweep configs/fig9_takeoff_velocity.yaml --out out/fig9
name: fig9_takeoff_velocity
base: default
sweep:
  - mode: grid                        # the frontier: maximize |v_LO| at each fixed gamma_LO
    values:
      thrust.objective: [takeoff_speed]
      speed: [4.0, 6.0]
      takeoff_angle_deg: [8, 10, 12, 14, 16, 18, 20, 22, 24, 26, 28, 30, 32, 34, 36, 38, 40]
  - mode: grid                        # the span optimum (gamma_LO free) of each speed
    values:
      thrust.objective: [span]
      speed: [4.0, 6.0]
      takeoff_angle_deg: [null]
stages: thrust                        # the takeoff state is all this figure needs
timeout: 600
chain: 1                              # cold starts: see docs/studies.md on warm starts
plot: fig9
