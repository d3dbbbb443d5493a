# CI-sized ablation (`-S ablation=ci`): the grid of default, tiny budgets, 2 seeds.
defaults:
  - default
  - _self_
name: ci
seeds: [0, 1]
max_attempts: 16
val_fraction: 0.25
stream:
  max_epochs: 2
  patience: 2
  val_check_interval: 1.0
windows:
  max_epochs: 1
  patience: 2
  val_check_interval: 0.5
