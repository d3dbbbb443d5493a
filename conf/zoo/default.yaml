# The model zoo (stages zoo_train@NAME, zoo): every model through one protocol, and the
# decision rule chosen by cross-validated predicted makespan on the training experiment.
name: default
# paper_fcn is the `train` stage's export (models/), not retrained; the others are
# trained by zoo_train with the budgets below (the four took 7 min in all on the shared
# 2-core box; CPU budgets, not tuned values).
models: [paper_fcn, khanna_fcn, gru, transformer, minirocket]
from_train_stage: paper_fcn
# merged over params `model` / `train` for that model (zoo_train and zoo both apply them)
budgets:
  khanna_fcn:
    train: {trainer: {max_epochs: 60}}   # ~4 s per epoch (with validation): 4 min
  gru:
    # stride 50, 4 epochs: 42 s measured in zoo_train (~10 s per epoch, not the 340 s
    # per epoch at stride 10 measured before); more would fit, see docs/models.md
    model: {train_stride: 50, val_stride: 50, max_epochs: 4}
  transformer:
    # stride 25, 10 epochs: 44 s measured (~4.4 s per epoch); more would fit, see docs/models.md
    model: {train_stride: 25, val_stride: 25, max_epochs: 10}
  minirocket:
    model: {train_stride: 50, val_stride: 25}   # fit on 6.5k windows: ~70 s
# the rule search (detect.inclusive and detect.start stay as conf/detect has them)
selection:
  thresholds: {start: 0.5, stop: 0.99, step: 0.01, extra: [0.9925, 0.995, 0.9975, 0.999, 0.9995]}
  # samples after the rule's start (first contact); offsets that are not a multiple of a
  # model's decision period are skipped for that model
  start_offsets: [0, 50, 100, 150, 200, 250, 300, 400, 500]
  folds: 5
  seed: ${seed}
# evaluate on at most this many attempts per set (null = all; the CI config sets it)
max_attempts: null
