# Recurrent rival. No stream shortcut (a GRU's state depends on the window start), so it
# trains on every 25th window for at most 20 epochs to stay within a CPU budget (one epoch
# at stride 10 took 340 s on the loaded 2-core box); Adam, standardised input.
name: gru
standardize: true
train_stride: 25
val_stride: 25
max_epochs: 20       # caps train.trainer.max_epochs: a CPU budget, not a tuned value
# offline evaluation scores every 25th window (0.5 s) and holds it: ~1,000 windows/s here,
# so every 20 ms step of the 436k reactive windows would take ~7 min (docs/decisions/0017-*)
decision_period: 25
net:
  _target_: preempt.models.recurrent.GRUClassifier
  in_channels: 6
  window: ${data.window}
  hidden: 32
  layers: 1
optimizer:
  _target_: torch.optim.Adam
  _partial_: true
  lr: 0.001
