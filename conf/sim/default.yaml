# The MuJoCo bearing cell (preempt.sim). Units: m, rad, s, N, N m, kg.
# Every key mirrors a field of preempt.sim.config; tests check the two agree.
# The closed loop's detector has its own model and training (sim.closed_loop.model /
# .train), composed from conf/model and conf/train: `dvc exp run -S model=...` or
# `-S train=ci` changes the train stage's predictor, not the simulator's (override with
# `-S 'model@sim.closed_loop.model=gru'` or `-S 'train@sim.closed_loop.train=ci'`).
defaults:
  - /model@closed_loop.model: paper_fcn
  - /train@closed_loop.train: paper
  - _self_
name: default
timestep: 0.001
lateral_sd: 0.000875        # the paper's N(0, 0.875 mm) in X and Y
geometry:
  bearing_diameter: 0.036
  bearing_height: 0.012
  clearance: 0.00005        # radial gap, bearing to hole wall (a close fit)
  chamfer: 0.0007           # 45 deg, calibrated: about half fail at 0.875 mm (docs/simulator.md)
  hole_depth: 0.008
  ring_outer_radius: 0.032
  plate_size: 0.12
  segments: 24
  friction: 0.3
  sensor_to_tip: 0.18       # lever F/T site -> bearing bottom (real data: T_y ~ 0.18 F_x)
drive:
  kp_xy: 10000.0            # stiff enough to stop on the chamfer (docs/simulator.md)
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
  # measured on the real training data before contact (docs/simulator.md)
  noise_sd: [0.26, 0.47, 0.62, 0.027, 0.024, 0.013]
  bias_sd: [0.27, 0.48, 0.65, 0.028, 0.028, 0.012]
  quantum: [0.1, 0.1, 0.1, 0.001, 0.001, 0.001]
skill:                      # the twist insert (scripted attempt and the tree); tuned to the
  approach_height: 0.02     # real timing and force (docs/simulator.md)
  approach_speed: 0.05
  descend_speed: 0.0022     # first contact ~6.5 s after the start (real 6.5 s)
  contact_force: 10.0       # F_z median ~-9.4 N in contact (real -8.8 N)
  overshoot: 0.003
  twist_deg: 15.0
  twist_speed: 0.03490658503988659   # 2 deg/s: an iteration ~10.3 s, a failure ~68 s
  lift: 0.001
  lift_speed: 0.001
  push_speed: 0.002
  at_z_tolerance: 0.0005
  iterations: 6
  timeout_s: 120.0
calibration:
  noise_levels_mm: [0.0, 0.5, 0.875, 1.25, 1.75]
  attempts: 60
  workers: 2
collect:                    # stage collect: the paper's sizes (250 attempts, 120 episodes)
  training_attempts: 250
  reactive_episodes: 120
  workers: 2
  seed: 0
closed_loop:                # stage sim_closed_loop: detector trained on collect's training data
  max_epochs: 60            # caps train.trainer.max_epochs (the paper's 250 for 250 attempts)
  reactive_episodes: 120     # the paper's 120 episodes per policy
  preemptive_episodes: 120
  workers: 2
  seed: 1                   # episodes' noise: independent of the training data's (seed 0)
