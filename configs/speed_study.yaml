# Speed study: the optimal long jump at approach speeds of 3-8 m/s: span, optimal takeoff angle,
# thrust stance time, horizontal speed lost in the thrust step.
# Run: ljump sweep configs/speed_study.yaml --out out/speed
name: speed_study
base: default
sweep:
  mode: grid
  values:
    speed: [3.0, 3.5, 4.0, 4.5, 5.0, 5.5, 6.0, 6.5, 7.0, 7.5, 8.0]   # [m/s]
stages: full
timeout: 600
chain: 1                              # cold starts: see docs/studies.md on warm starts
plot: speed
