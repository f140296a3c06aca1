# 48-case sweep used to measure parallel scaling (issue #5): 3 speeds x 4 GRF bounds x 4 CoM
# height bounds, full pipeline, a coarse mesh. Run it with --workers 1 and --workers 2 and
# compare the wall times:  ljump sweep configs/scaling_48.yaml --out out/s48_w2 --workers 2
name: scaling_48
base: default
set:
  transcription.intervals: 16
  transcription.graded_intervals: 6
sweep:
  mode: grid
  values:
    speed: [5.0, 6.0, 7.0]                                  # [m/s]
    thrust.max_vertical_grf: [3600.0, 3800.0, 4000.0, 4200.0]  # [N]
    thrust.min_com_height: [0.70, 0.71, 0.72, 0.73]         # [m]
stages: full
chain: 1
