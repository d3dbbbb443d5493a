# Idle wall time (seconds) of each long DVC stage on the project's 2-core box, measured by
# hand on 2026-12-15 (docs/timings.md, formerly the README's "long stages, measured
# then"): the only record of stage times until a timings record exists (issue 24). Input
# of `python -m preempt.blast_radius` (docs/blast_radius.md). Stages not listed (fetch,
# preprocess, experiment_stats, detect, makespan, report, every fig* stage) take seconds.
measured: 2026-12-15
machine: the project's 2-core box, nearly idle (docs/timings.md)
stages_s:
  train: 552                   # idle; zoo_train@paper_fcn copies it (decision 0044)
  ablation: 521                # 9 Hydra jobs
  zoo_train@paper_fcn: 0      # copies train's fit since decision 0044 (seconds)
  zoo_train@khanna_fcn: 80
  zoo_train@transformer: 66
  zoo_train@minirocket: 62
  zoo_train@gru: 40
  zoo: 114
  crossfit@paper_fcn: 2841     # 5 paper-size folds and the refit
  crossfit@khanna_fcn: 460
  crossfit@minirocket: 339
  crossfit@gru: 336
  crossfit@transformer: 329
  crossfit_extra@khanna_fcn: 1140   # "19 min" (the first fold shared the cores)
  crossfit_pretrain@khanna_fcn: 511
  sim_calibration: 208
  collect: 414
  sim_closed_loop: 417
