# The MuJoCo bearing cell (preempt.sim). Units: m, rad, s, N, N m, kg.
# Every key mirrors a field of preempt.sim.config; tests check the two agree.
name: default
timestep: 0.001
lateral_sd: 0.000875        # the paper's N(0, 0.875 mm) in X and Y
geometry:
  bearing_diameter: 0.036
  bearing_height: 0.012
  clearance: 0.0001         # radial gap, bearing to hole wall
  chamfer: 0.00035          # 45 deg, calibrated: about half fail at 0.875 mm (NOTES.md)
  hole_depth: 0.008
  ring_outer_radius: 0.032
  plate_size: 0.12
  segments: 24
  friction: 0.3
  sensor_to_tip: 0.18       # lever F/T site -> bearing bottom (real data: T_y ~ 0.18 F_x)
drive:
  kp_xy: 1000.0
  kp_z: 5000.0
  kp_rz: 5.0
  damping_ratio: 1.0
  force_xy: 15.0
  force_z: 30.0
  torque_rz: 1.0
  carriage_mass: 0.5
  settle_s: 0.5
  position_tolerance: 0.0002
  angle_tolerance: 0.01
sensor:
  sample_period_s: 0.02
  # measured on the real training data before contact (NOTES.md "Simulator")
  noise_sd: [0.26, 0.47, 0.62, 0.027, 0.024, 0.013]
  bias_sd: [0.27, 0.48, 0.65, 0.028, 0.028, 0.012]
  quantum: [0.1, 0.1, 0.1, 0.001, 0.001, 0.001]
skill:                      # the scripted attempt; mirrors preempt.bt.tree.TwistInsertParams
  approach_height: 0.02
  approach_speed: 0.05
  descend_speed: 0.005
  contact_force: 5.0
  overshoot: 0.002
  twist_deg: 15.0
  twist_speed: 0.5235987755982988
  lift: 0.001
  lift_speed: 0.005
  push_speed: 0.005
  at_z_tolerance: 0.0005
  iterations: 6
calibration:
  noise_levels_mm: [0.0, 0.5, 0.875, 1.25, 1.75]
  attempts: 60
  workers: 2
collect:                    # preempt collect: the paper's experiment sizes
  training_attempts: 250
  reactive_episodes: 120
