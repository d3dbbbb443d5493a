# The model zoo (stages zoo_train@NAME, zoo): every model through one protocol, and the
# decision rule chosen by cross-validated predicted makespan on the training experiment.
# The zoo's own base training (zoo.train, from conf/train): `dvc exp run -S train=ci`
# or `-S model=...` changes the train stage's predictor, not the zoo's.
defaults:
  - /train@train: paper
  - _self_
name: default
# every model is trained by zoo_train@NAME: its conf/model config and zoo.train with the
# budget below merged over them (CPU budgets, not tuned values; the four rivals took
# 7 min in all on the shared 2-core box, paper_fcn the paper's 250 epochs: `train`'s fit,
# copied where it composes to the same training, decision 0044)
models: [paper_fcn, khanna_fcn, gru, transformer, minirocket]
# the paired reference of every comparison: this model with the paper's rule
reference: paper_fcn
# merged over conf/model/NAME and zoo.train for that model (zoo_train and zoo apply them)
budgets:
  paper_fcn: {}   # the paper's training, as the train stage's default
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
# the cross-fitted detectors the zoo adds per model (stage crossfit@NAME): NAME@ensemble
# (mean P of the fold models) and NAME@refit (one model on every training attempt), their
# rules, policies and calibration chosen on the out-of-fold traces of every training
# attempt and judged once on verification; the best detector is chosen among them
# (decision 0035). [] = the zoo_train models alone.
deployed: [ensemble, refit]
# cross-fitting (stage crossfit NAME, preempt.training.crossfit): K outcome-stratified
# folds over the training attempts, each fold's model trained without its fold; the
# out-of-fold traces are what calibration (and the policy search) is fitted on
crossfit:
  folds: 5
  seed: ${seed}
  max_attempts: null      # null = every training attempt with a window
  refit: true             # also one model on all of them, beside the fold ensemble
  # merged over the model's zoo training (zoo.train and zoo.budgets.NAME): {} trains each
  # fold as the zoo trains the model (paper_fcn: the paper's 250 epochs per fold); zoo=ci
  # is CI-sized through its budgets
  budget: {}
  calibration:
    methods: [identity, temperature, platt, isotonic]
    weighting: attempt    # each attempt's windows weigh 1 in all (or: window)
    bins: 10              # reliability bins / ECE
# decision policies beside the fixed rules (preempt.analysis.policies; docs/stopping.md),
# fitted on the training traces with the selection's folds, judged once on verification
policies:
  # makespan-optimal stopping: horizon any = the full rule, end = issue 17's inequality
  # (abort vs never abort); commit = the paper's Pos (P(success) > detect.threshold) ends
  # the watching
  stopping:
    stop: {horizon: any, commit: false}
    stop_commit: {horizon: any, commit: true}
    stop_issue: {horizon: end, commit: false}
    stop_issue_commit: {horizon: end, commit: true}
    # the full rule on P(failure) calibrated as below (fitted on the training traces, a
    # fold's calibrator without its fold); commit keeps the paper's Pos, raw P(success) >
    # detect.threshold on the calibrated scale; absent `calibrated` = false (raw)
    stop_cal: {horizon: any, commit: false, calibrated: true}
    stop_commit_cal: {horizon: any, commit: true, calibrated: true}
  # the calibrated variants' calibrator (preempt.analysis.calibration): auto = the
  # candidate with the lowest cross-fitted window Brier score on the training traces (a
  # fold's choice made without the fold); all are monotone and keep the ranking;
  # weighting attempt = each attempt's windows weigh 1 in all
  calibration:
    method: auto
    candidates: [identity, temperature, platt, isotonic]
    weighting: attempt
  # extra cost of an abort over a natural failure (s); 0 = the makespan's own convention
  restart_cost_s: 0.0
  fixed_point: {iterations: 50, tolerance_s: 1.0e-6}
  # θ(t): one abort threshold per bin of time since the attempt's first sample
  timed_threshold:
    edges_s: [10.0, 15.0, 20.0, 30.0, 45.0]
    thresholds: {start: 0.3, stop: 0.99, step: 0.01, extra: [0.9925, 0.995, 0.9975, 0.999]}
    rounds: 3
  # episode bootstrap of the verification attempts (same replicates for every policy)
  bootstrap: {replicates: 2000, confidence: 0.95}
# per recording day (preempt.analysis.days, decision 0042): a day is the calendar date of
# an attempt's start in the lab's local time, hours from UTC; Boulder in September 2022 is
# MDT, UTC-6 (in UTC the training session and a preemptive session cross midnight)
days: {lab_utc_offset_h: -6.0}
