# Example sweep: span at 6 m/s against the GRF limit and the minimum CoM height (grid, 6 cases).
# Run: ljump sweep configs/sweep_example.yaml --out out/sweep_example
name: sweep_example
base: default                       # configs/default.yaml, or a path relative to this file
set:                                # fixed overrides for every case
  speed: 6.0                        # approach speed [m/s] (a sweep key, not a config key)
  transcription.intervals: 16       # coarse mesh: quick cases
  transcription.graded_intervals: 6
sweep:
  mode: grid                        # grid: every combination; zip: element-wise
  values:
    thrust.max_vertical_grf: [3500.0, 4000.0, 4500.0]   # [N]
    thrust.min_com_height: [0.70, 0.72]                 # [m]
stages: full                        # full: gait, thrust, landing | thrust: no landing step
timeout: 300                        # per-case limit [s]
chain: 1                            # cases per warm-start chain (1: each case starts cold)
