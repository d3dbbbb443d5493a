# MiniRocket (aeon) + ridge: a strong non-deep baseline. Not SGD-trained: fitted once on
# every 50th training window (the transform of all stride-1 windows does not fit in memory).
name: minirocket
standardize: false
train_stride: 50
val_stride: 10
# offline evaluation scores every 25th window (0.5 s) and holds it: aeon's transform does
# ~300 windows/s here (10,000 kernels), so every 20 ms step would take ~25 min
decision_period: 25
net:
  _target_: preempt.models.rocket.MiniRocketWindows
  in_channels: 6
  window: ${data.window}
  n_kernels: 10000
  max_dilations_per_kernel: 32
  seed: ${seed}
optimizer: null
