# The paper's dilated FCN (Watson & Correll, Materials & Methods; the authors' Keras code):
# 63,992 parameters on a 350 x 6 window. Raw F/T input (no standardisation), SGD as published.
name: paper_fcn
standardize: false
train_stride: 1
val_stride: 1
net:
  _target_: preempt.models.fcn.DilatedFCN
  in_channels: 6
  window: ${data.window}
  filters: [16, 16]
  kernels: [4, 4]
  dilations: [4, 8]
  pool: 4
  hidden: 50
  dropout: 0.5
optimizer:
  _target_: torch.optim.SGD
  _partial_: true
  lr: 0.001
  momentum: 0.125
