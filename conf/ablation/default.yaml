# The sampling ablation (stages `ablation`, `ablation_eval`; docs/models.md): does the
# project's stream sampling (one SGD step per 8,192-sample segment, loss summed / 256) train
# as well as the paper's random mini-batches of 256 windows? Each arm
# (conf/ablation/arm/NAME.yaml) x each seed is one job of one Hydra multirun of
# `python -m preempt.stages.train -m` (stage ablation: fit and export); each is compared at
# its best validation checkpoint (val/loss), with early stopping, and (stage ablation_eval,
# from the exported weights) by the downstream makespan (Eq. 1 from the paper's rule on the
# validation attempts).
# Budget: the whole stage <= 20 min on the 2-core box; so a seeded, outcome-balanced subset of
# the training attempts and per-arm epoch budgets (stream needs ~25x more epochs than windows
# for the same number of updates; windows is ~5-8x slower per window).
name: default
arms: [paper_stream, paper_windows, khanna_stream]
seeds: [0, 1, 2]
compare:                 # paired comparisons (by seed: same split, same initial weights)
  - {id: sampling, baseline: paper_stream, alternative: paper_windows}
  - {id: model, baseline: paper_stream, alternative: khanna_stream}
n_jobs: 1                # parallel jobs (> 1: hydra/launcher=joblib_local); on the 2-core box
threads: 2               #   two 1-thread jobs ran ~10x slower per step than one 2-thread job
max_attempts: 80         # of the 249 training attempts with a window (all: null)
val_fraction: 0.25       #   -> 60 train / 20 validation attempts per seed
stream:                  # arms with train.sampling=stream
  max_epochs: 80         #   ~13 steps per epoch: <= ~1,050 steps
  patience: 25           # early stopping, in validation checks (one per epoch)
  val_check_interval: 1.0
windows:                 # arms with train.sampling=windows (the paper's mini-batches)
  max_epochs: 14         #   ~380 steps per epoch: <= ~5,300 steps; about the wall time of stream
  patience: 16           # validation checks (four per epoch)
  val_check_interval: 0.25
