# Small patch transformer rival (35 tokens of 10 samples); strided windows like the GRU.
name: transformer
standardize: true
train_stride: 25
val_stride: 25
max_epochs: 20       # caps train.trainer.max_epochs: a CPU budget, not a tuned value
# offline evaluation scores every 5th window (0.1 s) and holds it (~5,000 windows/s here)
decision_period: 5
net:
  _target_: preempt.models.transformer.PatchTransformer
  in_channels: 6
  window: ${data.window}
  patch: 10
  d_model: 32
  heads: 4
  layers: 2
  ff: 64
  dropout: 0.1
optimizer:
  _target_: torch.optim.Adam
  _partial_: true
  lr: 0.001
