# The paper's early-failure rule (Materials & Methods, "Early Failure Identification"):
# from the first full window after first contact, classify the window ending at every
# 20 ms step; the first step where P(success) or P(failure) exceeds the threshold decides
# Pos / Neg; none before the attempt ends is non-classified (NCS / NCF).
name: paper
threshold: 0.9
# false: ">" (the paper's "exceeds"); true: ">="
inclusive: false
window: ${data.window}
# contact: the first window starts at first contact (the paper); first_sample: at sample 0
start: contact
# further delay of the first window, in samples (the authors' robot began ~107 later)
start_offset_samples: 0
# held-out evaluation set (never used for training or model selection), in-sample set,
# and the experiment whose recorded detector output is reconstructed
experiment: reactive
in_sample_experiment: training
recorded_experiment: preemptive
# counterfactual replay and bootstrap intervals (preempt.analysis.replay / bounds; seed: `seed`)
replay:
  # Monte Carlo episodes per bootstrap replicate
  episodes: 10000
  # bootstrap replicates (resampled episodes) for every interval
  replicates: 2000
  confidence: 0.95
