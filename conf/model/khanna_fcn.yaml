# Khanna & Narayan's dilated FCN, which the paper adapted (8 filters, kernel 2, dilations 2
# and 4); the dense width (50) is the paper's, since Khanna & Narayan do not give one.
name: khanna_fcn
standardize: false
train_stride: 1
val_stride: 1
net:
  _target_: preempt.models.fcn.DilatedFCN
  in_channels: 6
  window: ${data.window}
  filters: [8, 8]
  kernels: [2, 2]
  dilations: [2, 4]
  pool: 4
  hidden: 50
  dropout: 0.5
optimizer:
  _target_: torch.optim.SGD
  _partial_: true
  lr: 0.001
  momentum: 0.125
