# ljump default configuration. Every constant and bound the paper uses, SI units.
# Source: Wensing & Orin, ICRA 2014 (Tables I and III, Section III); DESIGN.md for the choices
# the paper leaves open. Override any key with `--set dotted.key=value` or `--config FILE`.

model:                      # Long Jump 3D-SLIP constants, Table I
  m1: 58.1                  # main mass [kg] (80% of the 72.6 kg humanoid)
  m2: 14.5                  # stance-leg mass [kg] (20%)
  r2: 0.25                  # rest radius of m2 on the leg [m] (~1/4 of the 0.975 m leg)
  k2: 14600.0               # m2 spring constant [N/m]
  d2: 316227766.01683795    # m2 damper constant, 10^8.5 [N s/m]
  c2: 2.8                   # exponent of the nonlinear spring-damper, eq (8) [-]
  g: 9.81                   # gravity [m/s^2]
  damper_epsilon: 1.0e-5    # smoothing length of |p2'|^c2 [m]: finite Hessian at touchdown (DESIGN 3)

gait:                       # steady-state 3D-SLIP running gait (DESIGN 4); see ljump/gait/settings.py
  tof_height: 0.98          # CoM height at top of flight [m]; must lie above the fold
  l_td: 0.97                # touchdown leg length, hip to foot [m] (Table III upper bound)
  k_s: 20000.0              # leg stiffness [N/m], the same at every speed
  hip_lateral_offset: 0.09  # w in p_hip = [0, +-w, 0]: humanoid hip half-width [m]; CoM at hip height (DESIGN 5)
  step_width: 0.05          # lateral distance between right and left footprints [m]
  stance_leg: right         # leg of the stance after the reported TOF: the thrust leg (eq 12 with phi<0 puts the foot under the CoM)
  intervals: 30             # RK4 shooting intervals over the gait stance
  substeps: 4               # RK4 substeps per interval
  periodicity_tol: 1.0e-9   # max |mirrored next TOF - TOF| after the adaptive re-simulation [m, m/s]
  polish: true              # Newton-polish the NLP gait on the adaptive (DOP853) step map

thrust:                     # Table III
  bounds:
    theta: [0.0, 0.7853981633974483]     # touchdown angle from vertical [rad], [0, pi/4]
    phi: [-0.7853981633974483, 0.7853981633974483]  # lateral touchdown angle [rad]
    l_td: [0.7, 0.97]                    # touchdown leg length [m]
    k_s: [10000.0, 100000.0]             # leg stiffness [N/m] (10-100 kN/m)
    b_a: [-2.0, 2.0]                     # leg lengthening parameter [m/rad]
    stance_time: [0.05, 0.6]             # stance duration search range [s] (not in the paper)
  max_vertical_grf: 4000.0  # maximum vertical GRF [N]
  grf_limit: spring         # which force the 4 kN bounds: spring (f_s r_z) | total (m1 a1 + m2 a2 - m g)
  min_com_height: 0.72      # minimum CoM height during stance [m]
  max_liftoff_leg_length: 1.0   # |p_c - p_f| at liftoff [m]
  liftoff_lateral_velocity: 0.0 # CoM lateral velocity at liftoff [m/s] (equality)
  min_takeoff_angle: null   # optional lower bound on the takeoff-velocity angle [rad]
  max_takeoff_angle: null   # optional upper bound [rad]
  objective: span           # span (the paper) | takeoff_speed (maximal |v_LO|, for Fig. 9)
  terms:                    # built-in optional terms (ljump/jump/builtin_terms.py); null = off
    friction_cone:
      mu: null              # ||F_xy|| <= mu F_z over the stance [-]
      force: spring         # spring: leg-spring force f_s r_hat | total: total GRF (its passive impact reaches ||F_xy||/F_z ~2.4 at 6 m/s; mu = 1.2 does not solve)
    max_horizontal_grf:
      limit: null           # upper bound on ||F_xy|| over the stance [N]
      force: spring         # spring | total, as for friction_cone (total: the passive impact is several kN)
    board:                  # stance-foot board: the takeoff board (thrust foot x)
      x: null               # world x of the board centre [m]
      half_width: 0.0       # allowed |foot x - x| [m]; 0 fixes the foot at x
    obstacle:               # CoM height >= min_com_height over x in [x_start, x_end] in the flight after liftoff
      x_start: null         # world x where the obstacle starts [m] (must lie after liftoff)
      x_end: null           # world x where it ends [m]
      min_com_height: null  # required CoM height over it [m]

landing:                    # Section III-B: same variables and bounds as the thrust step
  bounds:
    theta: [0.0, 0.7853981633974483]
    phi: [-0.7853981633974483, 0.7853981633974483]
    l_td: [0.7, 0.97]
    k_s: [10000.0, 100000.0]
    b_a: [-2.0, 2.0]
    stance_time: [0.05, 0.6]
  max_vertical_grf: 4000.0  # [N], same signal as thrust.grf_limit
  min_com_height: 0.72      # [m]
  min_touchdown_leg_length: 0.85  # |p_c - p_f| at touchdown [m], lower bound
  max_liftoff_leg_length: null    # optional |p_c - p_f| bound at liftoff [m]; not in the paper's landing step.
                                  # 1.0 makes the exact return infeasible at 6 m/s (use return_mode: least_squares)
  position_weight: 1.0      # weight of the TOF height error [1/m^2]
  velocity_weight: 1.0      # weight of the TOF velocity error [s^2/m^2]
  return_mode: exact        # exact: next TOF = gait TOF as constraints, step closest to a gait step | least_squares: paper's objective only
  terms:                    # built-in optional terms (ljump/jump/builtin_terms.py); null = off
    friction_cone:
      mu: null              # ||F_xy|| <= mu F_z over the stance [-]
      force: spring         # spring: leg-spring force f_s r_hat | total: total GRF
    max_horizontal_grf:
      limit: null           # upper bound on ||F_xy|| over the stance [N]
      force: spring         # spring | total, as for friction_cone
    board:                  # stance-foot board (landing foot x)
      x: null               # world x of the board centre [m]
      half_width: 0.0       # allowed |foot x - x| [m]; 0 fixes the foot at x
    obstacle:               # CoM height >= min_com_height over x in [x_start, x_end] in the flight after liftoff
      x_start: null         # world x where the obstacle starts [m] (must lie after liftoff)
      x_end: null           # world x where it ends [m]
      min_com_height: null  # required CoM height over it [m]

transcription:              # DESIGN 6
  method: collocation       # collocation | multiple_shooting
  intervals: 34             # stance intervals
  degree: 3                 # collocation degree
  scheme: radau             # radau | legendre
  substeps: 4               # RK4 substeps per shooting interval (4: landing TOF error < 1e-7)
  graded_fraction: 0.12     # share of stance time meshed finely after touchdown [-]: the stiff damper
                            # transient and the passive GRF peak (~5-10 ms after TD, 4-5 ms wide)
  graded_intervals: 14      # intervals inside that share, ~1 ms each (0: uniform mesh)

solver:                     # IPOPT
  tol: 1.0e-8
  constr_viol_tol: 1.0e-8
  max_iter: 500
  print_level: 0
  linear_solver: mumps
  mu_strategy: monotone      # adaptive | monotone (monotone + small mu_init: ~15 instead of ~27 iterations)
  mu_init: 1.0e-4           # initial barrier parameter (the guess is a near-feasible forward simulation)
  codegen: false            # compile per-call derivatives (cached on disk): ~1.5x faster solves after a ~5 s compile

conventions:                # recorded in result.json
  m2_touchdown_velocity: com   # com: m2 moves with the CoM at touchdown | leg
  leg_twist: min_rotation      # how x2, y2 are chosen about r_hat at touchdown
