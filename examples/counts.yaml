# Outcome counts and mean times of reactive attempts, each classified after the fact by
# the classifier you consider (docs/formats.md#countsyaml).
#   preempt makespan observed examples/counts.yaml
#   preempt makespan decide examples/counts.yaml
counts:          # attempts per outcome; all six, 0 where none was seen
  tp: 51         # success, classified positive
  fn: 6          # success, classified negative (would have been aborted)
  tn: 34         # failure, classified negative (caught)
  fp: 4          # failure, classified positive
  ncs: 3         # success, never classified
  ncf: 2         # failure, never classified
times:           # seconds; a mean (n then defaults), or {mean, n}
  mts_s: 20.0                   # mean duration of the successes (n: tp + fn + ncs)
  mtf_s: 45.0                   # mean duration of the failures (n: tn + fp + ncf)
  mtn_s: {mean: 8.0, n: 40}     # mean time to the negative classification (n: tn + fn)
