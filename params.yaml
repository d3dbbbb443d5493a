data:
  name: real
  source:
    repo_url: https://github.com/correlllab/Preemptive-BT_WRS-Bearing-Data
    commit: 9775c73a49cce6b34b6e54ccdb9a4bd34c8cae01
    archive_url: '{repo_url}/archive/{commit}.tar.gz'
    manifest: data/checksums/Preemptive-BT_WRS-Bearing-Data-9775c73a49cce6b34b6e54ccdb9a4bd34c8cae01.SHA256SUMS
    timeout_s: 60
    skip:
    - .gitignore
  experiments:
    training: Twist-Training
    reactive: Twist-Reactive-Verification
    preemptive: Twist-Preemptive-Verification
  sample_period_s: 0.02
  window: 350
  contact:
    baseline_samples: 25
    threshold_n: 3.0
    min_index: 150
  detector:
    decision_threshold: 0.9
  preprocess:
    workers: 1
stats:
  time_source: samples
  sd_ddof: 0
  bootstrap_resamples: 10000
  confidence: 0.95
makespan:
  step_s: 1.0
  seed: 0
  apply_validity: true
  simulate_episodes: 200000
  predictor_placeholder:
    source: assumed placeholder, replaced by the detect stage
    mtn_s: 36.26
    pos_given_success: 0.6
    neg_given_success: 0.1
    neg_given_failure: 0.5
    pos_given_failure: 0.1
  sweep:
    points: 101
    time_factor: 3.0
    parameters:
    - p_fail
    - pos_given_success
    - neg_given_success
    - neg_given_failure
    - pos_given_failure
    - mtn_s
    - mtf_s
    - mts_s
seed: 0
