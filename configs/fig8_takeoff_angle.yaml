# Paper Fig. 8: span against a fixed takeoff-velocity angle gamma_LO at a 6 m/s approach.
# Run: ljump sweep configs/fig8_takeoff_angle.yaml --out out/fig8
# Writes results.csv, cases/*.json, fig8_takeoff_angle.png and fig8_takeoff_angle_summary.json.
name: fig8_takeoff_angle
base: default
set:
  speed: 6.0                          # approach speed [m/s]
sweep:
  - mode: grid                        # gamma_LO fixed (both takeoff-angle bounds) at 8..40 deg
    values:
      takeoff_angle_deg: [8, 10, 12, 14, 16, 18, 20, 22, 24, 26, 28, 30, 32, 34, 36, 38, 40]
  - mode: grid                        # the unconstrained optimum (gamma_LO free)
    values:
      takeoff_angle_deg: [null]
stages: full                          # thrust and landing: both span measures
timeout: 600                          # per case [s]
chain: 1                              # warm starts halve IPOPT iterations but save no wall time here (docs/studies.md)
plot: fig8
