# @package _global_
# Ablation arm khanna_stream: model khanna_fcn, train.sampling=stream, budget from params ablation.stream.
defaults:
  - override /model: khanna_fcn
train:
  sampling: stream
  max_attempts: ${ablation.max_attempts}
  val_fraction: ${ablation.val_fraction}
  early_stopping_patience: ${ablation.stream.patience}
  trainer:
    max_epochs: ${ablation.stream.max_epochs}
    val_check_interval: ${ablation.stream.val_check_interval}
