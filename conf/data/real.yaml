# The public bearing-insertion dataset (Watson & Correll), pinned to one commit.
name: real
source:
  repo_url: https://github.com/correlllab/Preemptive-BT_WRS-Bearing-Data
  commit: 9775c73a49cce6b34b6e54ccdb9a4bd34c8cae01
  # GitHub's source archive of that commit; {repo_url} and {commit} are filled by fetch
  # (str.format on these two names only, not OmegaConf interpolation).
  archive_url: "{repo_url}/archive/{commit}.tar.gz"
  manifest: data/checksums/Preemptive-BT_WRS-Bearing-Data-9775c73a49cce6b34b6e54ccdb9a4bd34c8cae01.SHA256SUMS
  timeout_s: 60
  # archive members outside the manifest that are not data: fetch leaves them out
  skip: [.gitignore]
# experiment key -> folder of the dataset (one CSV per attempt, no header)
experiments:
  training: Twist-Training
  reactive: Twist-Reactive-Verification
  preemptive: Twist-Preemptive-Verification
# The F/T stream is sampled at 50 Hz; the classifier's window is 350 samples (7 s).
sample_period_s: 0.02
window: 350
# First contact (the first Fz spike after the approach): the first sample from min_index
# on whose |Fz - median of the baseline_samples before it| exceeds threshold_n (N).
contact:
  baseline_samples: 25
  threshold_n: 3.0
  min_index: 150
# The recorded detector "decides" when P(success) or P(failure) first exceeds this.
detector:
  decision_threshold: 0.9
# Processes parsing files (1: the parse is I/O- and pyarrow-bound; a pool only adds pickling).
preprocess:
  workers: 1
