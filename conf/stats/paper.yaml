# Conventions for the experiment's own statistics (stage experiment_stats).
# Which of these reproduces each printed number is reported, not tuned: every
# alternative is computed and listed beside the chosen one in results.md.
time_source: timestamps     # timestamps (last - first) | samples (count x sample period)
sd_ddof: 1                  # 1: sample SD; 0: population SD
bootstrap_resamples: 10000
confidence: 0.95
