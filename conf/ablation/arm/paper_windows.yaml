# @package _global_
# Ablation arm paper_windows: model paper_fcn, train.sampling=windows, budget from params ablation.windows.
defaults:
  - override /model: paper_fcn
train:
  sampling: windows
  max_attempts: ${ablation.max_attempts}
  val_fraction: ${ablation.val_fraction}
  early_stopping_patience: ${ablation.windows.patience}
  trainer:
    max_epochs: ${ablation.windows.max_epochs}
    val_check_interval: ${ablation.windows.val_check_interval}
