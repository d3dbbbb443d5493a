# CI-sized training: a balanced subset of 24 attempts, 2 epochs of 4 steps, strided validation.
defaults:
  - paper
  - _self_
name: ci
max_attempts: 24
threads: 1             # CI's own pin: its golden hashes are of 1-thread training
val_fraction: 0.25
val_stride: 5
trainer:
  max_epochs: 2
  limit_train_batches: 4
  log_every_n_steps: 1
