# The paper's training: 250 epochs, batch 256 (SGD settings live in conf/model).
# An epoch = every stride-1 window (model.train_stride) of every training attempt, once.
# sampling: stream = one step per `segment` samples of the permuted, concatenated attempts,
#   gradient = sum over its windows / batch_size (linear scaling); windows = the paper's
#   mini-batches of batch_size random windows drawn from the current group. See docs/decisions/0009-stream-sampling.md.
name: paper
experiment: training   # never the verification experiments: they are held out
val_fraction: 0.2      # attempt-level, seeded, stratified by outcome
sampling: stream
segment: 8192          # stream: samples per step (~4 attempts; fixed shape); null = whole
attempts_per_step: 4   #   attempts, attempts_per_step at a time (also the windows-mode group)
batch_size: 256
train_stride: null     # null = the model's own stride (conf/model: 1 for the FCNs)
val_stride: null
max_attempts: null     # null = all attempts of the experiment
monitor: val/loss
monitor_mode: min
early_stopping_patience: null
resume: true           # continue from checkpoints/last.ckpt when present
deterministic: true
threads: 2             # torch threads, pinned: the CPU kernels split their sums by the
                       # thread count, so the weights depend on it (torch's default is the
                       # core count: 2 on the box the committed models were trained on)
trainer:               # passed to lightning.Trainer as is: multi-device is a config away
  max_epochs: 250
  accelerator: cpu
  devices: 1
  strategy: auto
  precision: 32-true
  log_every_n_steps: 10
  check_val_every_n_epoch: 1
  limit_train_batches: null
  limit_val_batches: null
