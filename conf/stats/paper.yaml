# Conventions for the experiment's own statistics (stage experiment_stats).
# Which of these reproduces each printed number is reported, not tuned: every
# alternative is computed and listed beside the chosen one in results.md.
time_source: samples        # samples (count x 20 ms) | timestamps (last - first)
sd_ddof: 0                  # 0: population SD; 1: sample SD
bootstrap_resamples: 10000
confidence: 0.95
