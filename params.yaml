data:
  name: real
  source:
    repo_url: https://github.com/correlllab/Preemptive-BT_WRS-Bearing-Data
    commit: 9775c73a49cce6b34b6e54ccdb9a4bd34c8cae01
    archive_url: '{repo_url}/archive/{commit}.tar.gz'
    manifest: data/checksums/Preemptive-BT_WRS-Bearing-Data-9775c73a49cce6b34b6e54ccdb9a4bd34c8cae01.SHA256SUMS
    timeout_s: 60
    skip:
    - .gitignore
  experiments:
    training: Twist-Training
    reactive: Twist-Reactive-Verification
    preemptive: Twist-Preemptive-Verification
  sample_period_s: 0.02
  window: 350
  contact:
    baseline_samples: 25
    threshold_n: 3.0
    min_index: 150
  detector:
    decision_threshold: 0.9
  preprocess:
    workers: 1
stats:
  time_source: samples
  sd_ddof: 0
  bootstrap_resamples: 10000
  confidence: 0.95
model:
  name: paper_fcn
  standardize: false
  train_stride: 1
  val_stride: 1
  net:
    _target_: preempt.models.fcn.DilatedFCN
    in_channels: 6
    window: 350
    filters:
    - 16
    - 16
    kernels:
    - 4
    - 4
    dilations:
    - 4
    - 8
    pool: 4
    hidden: 50
    dropout: 0.5
  optimizer:
    _target_: torch.optim.SGD
    _partial_: true
    lr: 0.001
    momentum: 0.125
train:
  name: paper
  experiment: training
  val_fraction: 0.2
  sampling: stream
  segment: 8192
  attempts_per_step: 4
  batch_size: 256
  train_stride: null
  val_stride: null
  max_attempts: null
  monitor: val/loss
  monitor_mode: min
  early_stopping_patience: null
  resume: true
  deterministic: true
  threads: 2
  trainer:
    max_epochs: 250
    accelerator: cpu
    devices: 1
    strategy: auto
    precision: 32-true
    log_every_n_steps: 10
    check_val_every_n_epoch: 1
    limit_train_batches: null
    limit_val_batches: null
detect:
  name: paper
  threshold: 0.9
  inclusive: false
  window: 350
  start: contact
  start_offset_samples: 0
  experiment: reactive
  in_sample_experiment: training
  recorded_experiment: preemptive
  replay:
    episodes: 10000
    replicates: 2000
    confidence: 0.95
zoo:
  train:
    name: paper
    experiment: training
    val_fraction: 0.2
    sampling: stream
    segment: 8192
    attempts_per_step: 4
    batch_size: 256
    train_stride: null
    val_stride: null
    max_attempts: null
    monitor: val/loss
    monitor_mode: min
    early_stopping_patience: null
    resume: true
    deterministic: true
    threads: 2
    trainer:
      max_epochs: 250
      accelerator: cpu
      devices: 1
      strategy: auto
      precision: 32-true
      log_every_n_steps: 10
      check_val_every_n_epoch: 1
      limit_train_batches: null
      limit_val_batches: null
  name: default
  models:
  - paper_fcn
  - khanna_fcn
  - gru
  - transformer
  - minirocket
  reference: paper_fcn
  budgets:
    paper_fcn: {}
    khanna_fcn:
      train:
        trainer:
          max_epochs: 60
    gru:
      model:
        train_stride: 50
        val_stride: 50
        max_epochs: 4
    transformer:
      model:
        train_stride: 25
        val_stride: 25
        max_epochs: 10
    minirocket:
      model:
        train_stride: 50
        val_stride: 25
  selection:
    thresholds:
      start: 0.5
      stop: 0.99
      step: 0.01
      extra:
      - 0.9925
      - 0.995
      - 0.9975
      - 0.999
      - 0.9995
    start_offsets:
    - 0
    - 50
    - 100
    - 150
    - 200
    - 250
    - 300
    - 400
    - 500
    folds: 5
    seed: 0
  max_attempts: null
  deployed:
  - ensemble
  - refit
  crossfit:
    folds: 5
    seed: 0
    max_attempts: null
    refit: true
    budget: {}
    calibration:
      methods:
      - identity
      - temperature
      - platt
      - isotonic
      weighting: attempt
      bins: 10
  policies:
    stopping:
      stop:
        horizon: any
        commit: false
      stop_commit:
        horizon: any
        commit: true
      stop_issue:
        horizon: end
        commit: false
      stop_issue_commit:
        horizon: end
        commit: true
      stop_cal:
        horizon: any
        commit: false
        calibrated: true
      stop_commit_cal:
        horizon: any
        commit: true
        calibrated: true
    calibration:
      method: auto
      candidates:
      - identity
      - temperature
      - platt
      - isotonic
      weighting: attempt
    restart_cost_s: 0.0
    fixed_point:
      iterations: 50
      tolerance_s: 1.0e-06
    timed_threshold:
      edges_s:
      - 10.0
      - 15.0
      - 20.0
      - 30.0
      - 45.0
      thresholds:
        start: 0.3
        stop: 0.99
        step: 0.01
        extra:
        - 0.9925
        - 0.995
        - 0.9975
        - 0.999
      rounds: 3
    bootstrap:
      replicates: 2000
      confidence: 0.95
  days:
    lab_utc_offset_h: -6.0
makespan:
  step_s: 1.0
  seed: 0
  apply_validity: true
  simulate_episodes: 200000
  predictor_placeholder:
    source: assumed placeholder, replaced by the detect stage
    mtn_s: 36.26
    pos_given_success: 0.6
    neg_given_success: 0.1
    neg_given_failure: 0.5
    pos_given_failure: 0.1
  sweep:
    points: 101
    time_factor: 3.0
    parameters:
    - p_fail
    - pos_given_success
    - neg_given_success
    - neg_given_failure
    - pos_given_failure
    - mtn_s
    - mtf_s
    - mts_s
sim:
  closed_loop:
    model:
      name: paper_fcn
      standardize: false
      train_stride: 1
      val_stride: 1
      net:
        _target_: preempt.models.fcn.DilatedFCN
        in_channels: 6
        window: 350
        filters:
        - 16
        - 16
        kernels:
        - 4
        - 4
        dilations:
        - 4
        - 8
        pool: 4
        hidden: 50
        dropout: 0.5
      optimizer:
        _target_: torch.optim.SGD
        _partial_: true
        lr: 0.001
        momentum: 0.125
    train:
      name: paper
      experiment: training
      val_fraction: 0.2
      sampling: stream
      segment: 8192
      attempts_per_step: 4
      batch_size: 256
      train_stride: null
      val_stride: null
      max_attempts: null
      monitor: val/loss
      monitor_mode: min
      early_stopping_patience: null
      resume: true
      deterministic: true
      threads: 2
      trainer:
        max_epochs: 250
        accelerator: cpu
        devices: 1
        strategy: auto
        precision: 32-true
        log_every_n_steps: 10
        check_val_every_n_epoch: 1
        limit_train_batches: null
        limit_val_batches: null
    max_epochs: 60
    reactive_episodes: 120
    preemptive_episodes: 120
    workers: 2
    seed: 1
  name: default
  timestep: 0.001
  lateral_sd: 0.000875
  geometry:
    bearing_diameter: 0.036
    bearing_height: 0.012
    clearance: 5.0e-05
    chamfer: 0.0007
    hole_depth: 0.008
    ring_outer_radius: 0.032
    plate_size: 0.12
    segments: 24
    friction: 0.3
    sensor_to_tip: 0.18
  drive:
    kp_xy: 10000.0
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
    noise_sd:
    - 0.26
    - 0.47
    - 0.62
    - 0.027
    - 0.024
    - 0.013
    bias_sd:
    - 0.27
    - 0.48
    - 0.65
    - 0.028
    - 0.028
    - 0.012
    quantum:
    - 0.1
    - 0.1
    - 0.1
    - 0.001
    - 0.001
    - 0.001
  skill:
    approach_height: 0.02
    approach_speed: 0.05
    descend_speed: 0.0022
    contact_force: 10.0
    overshoot: 0.003
    twist_deg: 15.0
    twist_speed: 0.03490658503988659
    lift: 0.001
    lift_speed: 0.001
    push_speed: 0.002
    at_z_tolerance: 0.0005
    iterations: 6
    timeout_s: 120.0
  calibration:
    noise_levels_mm:
    - 0.0
    - 0.5
    - 0.875
    - 1.25
    - 1.75
    attempts: 60
    workers: 2
  collect:
    training_attempts: 250
    reactive_episodes: 120
    workers: 2
    seed: 0
figures:
  dpi: 200
  formats:
  - png
  - pdf
  font_size: 8
  palette:
    reactive: '#E69F00'
    preemptive: '#0072B2'
    oracle: '#009E73'
    ours: '#CC79A7'
    neutral: '#999999'
  edges:
    success: '#009E73'
    failure: '#D55E00'
    negative: '#E69F00'
    catastrophic: '#000000'
  outcomes:
    success: '#009E73'
    failure: '#D55E00'
    preempted: '#56B4E9'
  histogram_bin_s: 20
dataset:
  name: real
  raw: data/raw
  preemptive_raw: data/raw
  store: data/store
ablation:
  name: default
  arms:
  - paper_stream
  - paper_windows
  - khanna_stream
  seeds:
  - 0
  - 1
  - 2
  compare:
  - id: sampling
    baseline: paper_stream
    alternative: paper_windows
  - id: model
    baseline: paper_stream
    alternative: khanna_stream
  n_jobs: 1
  threads: 2
  max_attempts: 80
  val_fraction: 0.25
  stream:
    max_epochs: 80
    patience: 25
    val_check_interval: 1.0
  windows:
    max_epochs: 14
    patience: 16
    val_check_interval: 0.25
seed: 0
