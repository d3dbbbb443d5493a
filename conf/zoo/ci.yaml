# CI-sized zoo: a few training steps per model, a coarse rule grid, 40 verification attempts.
defaults:
  - default
  - _self_
name: ci
train: {threads: 1}    # CI's own pin (conf/train/ci.yaml): zoo.train is the paper's otherwise
budgets:
  paper_fcn:
    # = conf/train/ci.yaml, so zoo_train@paper_fcn copies train's fit (log cadence included)
    train: {max_attempts: 24, val_fraction: 0.25, val_stride: 5, trainer: {max_epochs: 2, limit_train_batches: 4, log_every_n_steps: 1}}
  khanna_fcn:
    train: {max_attempts: 24, val_fraction: 0.25, val_stride: 5, trainer: {max_epochs: 1, limit_train_batches: 2}}
  gru:
    model: {train_stride: 200, val_stride: 200, max_epochs: 1, decision_period: 50}
    train: {max_attempts: 24, val_fraction: 0.25, trainer: {max_epochs: 1, limit_train_batches: 2}}
  transformer:
    model: {train_stride: 100, val_stride: 100, max_epochs: 1, decision_period: 50}
    train: {max_attempts: 24, val_fraction: 0.25, trainer: {max_epochs: 1, limit_train_batches: 2}}
  minirocket:
    model: {train_stride: 200, val_stride: 200, decision_period: 50, net: {n_kernels: 84}}
    train: {max_attempts: 24, val_fraction: 0.25}
selection:
  # from 0.8: a barely trained CI model at 0.5 can abort every success (Eq. 1 infinite)
  thresholds: {start: 0.8, stop: 0.95, step: 0.05, extra: [0.99]}
  start_offsets: [0, 50, 100]
  folds: 3
max_attempts: 40
crossfit:
  folds: 3                # the fewest with which calibration `auto` can choose within a fold
  max_attempts: 24        # a CI-sized cross-fit: 3 folds of 8 attempts
  refit: false            # the suite's time: the refit is tested in tests/stages/test_stages_zoo.py
deployed: [ensemble]
policies:
  timed_threshold:
    edges_s: [10.0, 20.0]
    thresholds: {start: 0.5, stop: 0.95, step: 0.05, extra: [0.99]}
    rounds: 2
  bootstrap: {replicates: 200, confidence: 0.95}
