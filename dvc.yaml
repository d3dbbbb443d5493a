# The pipeline: raw CSV -> validate -> Parquet store -> statistics -> ... -> results table.
# Each stage runs one `preempt` subcommand; paths are named here and nowhere else.
stages:
  # PREEMPT_DATA_MIRROR (a local copy of the archive) is deliberately not a dependency:
  # mirror and upstream are byte-identical, which the committed manifest verifies per file.
  fetch:
    cmd: preempt fetch --out data/raw
    deps:
      - data/checksums/Preemptive-BT_WRS-Bearing-Data-9775c73a49cce6b34b6e54ccdb9a4bd34c8cae01.SHA256SUMS
      - src/preempt/data/fetch.py
      - src/preempt/data/cli_fetch.py
    params:
      - data.source
    outs:
      - data/raw

  preprocess:
    cmd: preempt preprocess --raw data/raw --out data/store
    deps:
      - data/raw
      - src/preempt/data/cli_preprocess.py
      - src/preempt/data/preprocess.py
      - src/preempt/data/validate.py
      - src/preempt/data/contact.py
      - src/preempt/data/store.py
    params:
      - data.experiments
      - data.contact
      - data.detector
      - data.preprocess
    outs:
      - data/store

  experiment_stats:
    cmd: preempt experiment-stats --store data/store --out metrics/experiment_stats.json
      --results metrics/results/experiment_stats.json
    deps:
      - data/store
      - src/preempt/stats.py
      - src/preempt/paper.py
      - src/preempt/data/episodes.py
    params:
      - data.sample_period_s
      - stats
      - seed
    metrics:
      - metrics/experiment_stats.json:
          cache: false
    outs:
      - metrics/results/experiment_stats.json:
          cache: false

  # The FCN failure predictor (default: the paper's configuration; `dvc exp run -S
  # model=gru` or `-S train=ci` for others). Lightning checkpoints persist in
  # checkpoints/train so an interrupted run resumes from last.ckpt.
  train:
    cmd: preempt train --store data/store --out models --work-dir checkpoints/train
      --metrics metrics/train.json --live-dir metrics/train_live
      --results metrics/results/train.json
    deps:
      - data/store
      - src/preempt/train.py
      - src/preempt/training
      - src/preempt/models
    params:
      - model
      - train
      - data.window
      - seed
    outs:
      - models
      - checkpoints/train:
          persist: true
      - metrics/results/train.json:
          cache: false
    metrics:
      - metrics/train.json:
          cache: false
      - metrics/train_live/metrics.json:
          cache: false
    plots:
      - metrics/train_live/plots/metrics:
          cache: false
          x: step

  # The makespan model: closed forms derived from the chains of Fig. 3, checked against
  # Eq. 9 / Eq. 1 as printed; the Fig. 6 sweep table around the predictor's operating
  # point measured by `detect` (without --operating-point it uses the labelled placeholder
  # of params makespan.predictor_placeholder).
  makespan:
    cmd: preempt makespan stage --stats metrics/experiment_stats.json --params params.yaml
      --operating-point metrics/detect_operating_point.json
      --fragment metrics/results/makespan.json --metrics metrics/makespan.json
      --sweep metrics/makespan_sweep.csv
    deps:
      - metrics/experiment_stats.json
      - metrics/detect_operating_point.json
      - src/preempt/makespan
    params:
      - makespan
    metrics:
      - metrics/makespan.json:
          cache: false
    outs:
      - metrics/results/makespan.json:
          cache: false
      - metrics/makespan_sweep.csv:
          cache: false

  # Early failure detection: the trained detector with the paper's rule (conf/detect) on
  # the held-out reactive experiment (and in-sample on training); the authors' recorded
  # detector reconstructed on the preemptive one; Eq. 1 from our confusion matrix.
  detect:
    cmd: preempt detect --store data/store --model models/model.pt
      --experiment-stats metrics/experiment_stats.json --out metrics/detect.json
      --results metrics/results/detect.json --decisions metrics/detect_decisions.csv
      --operating-point metrics/detect_operating_point.json --no-progress
    deps:
      - data/store
      - models
      - metrics/experiment_stats.json
      - src/preempt/detect
      - src/preempt/makespan/formulas.py
      - src/preempt/paper.py
    params:
      - detect
      - data.window
      - data.sample_period_s
      - stats.time_source
    metrics:
      - metrics/detect.json:
          cache: false
    outs:
      - metrics/results/detect.json:
          cache: false
      - metrics/detect_decisions.csv:
          cache: false
      - metrics/detect_operating_point.json:
          cache: false

  sim_calibration:
    cmd: preempt sim-calibrate --out metrics/sim
      --results metrics/results/sim_calibration.json
    deps:
      - src/preempt/bt/robot.py
      - src/preempt/sim/attempt.py
      - src/preempt/sim/calibrate.py
      - src/preempt/sim/command.py
      - src/preempt/sim/config.py
      - src/preempt/sim/robot.py
      - src/preempt/sim/scene.py
      - src/preempt/sim/sensor.py
    params:
      - sim
      - seed
    metrics:
      - metrics/sim/calibration.json:
          cache: false
    outs:
      - metrics/sim/calibration.csv:
          cache: false
      - metrics/results/sim_calibration.json:
          cache: false

  report:
    cmd: preempt report metrics/results/experiment_stats.json metrics/results/makespan.json
      metrics/results/train.json metrics/results/detect.json
      metrics/results/sim_calibration.json
      --json paper_figures/results.json --md paper_figures/results.md
      --metrics paper_figures/metrics.json
    deps:
      - metrics/results/experiment_stats.json
      - metrics/results/makespan.json
      - metrics/results/train.json
      - metrics/results/detect.json
      - metrics/results/sim_calibration.json
      - src/preempt/report.py
      - src/preempt/results.py
    metrics:
      - paper_figures/results.json:
          cache: false
      - paper_figures/metrics.json:
          cache: false
    outs:
      - paper_figures/results.md:
          cache: false

  # Paper figures: one stage per figure, each depending on exactly what it reads
  # (preempt.figures; formats and palette in params `figures`). Outputs are committed.

  fig2a_mdp_reactive:
    cmd: preempt figure fig2a_mdp_reactive --out paper_figures/fig2a_mdp_reactive
      --makespan metrics/makespan.json
    deps:
      - metrics/makespan.json
      - src/preempt/figures/chains.py
      - src/preempt/makespan/chains.py
      - src/preempt/makespan/spec.py
      - src/preempt/figures/command.py
      - src/preempt/figures/style.py
    params:
      - figures
    outs:
      - paper_figures/fig2a_mdp_reactive.dot:
          cache: false
      - paper_figures/fig2a_mdp_reactive.png:
          cache: false
      - paper_figures/fig2a_mdp_reactive.pdf:
          cache: false

  fig2b_mdp_preemptive:
    cmd: preempt figure fig2b_mdp_preemptive --out paper_figures/fig2b_mdp_preemptive
      --makespan metrics/makespan.json
    deps:
      - metrics/makespan.json
      - src/preempt/figures/chains.py
      - src/preempt/makespan/chains.py
      - src/preempt/makespan/spec.py
      - src/preempt/figures/command.py
      - src/preempt/figures/style.py
    params:
      - figures
    outs:
      - paper_figures/fig2b_mdp_preemptive.dot:
          cache: false
      - paper_figures/fig2b_mdp_preemptive.png:
          cache: false
      - paper_figures/fig2b_mdp_preemptive.pdf:
          cache: false

  fig3a_mjp_reactive:
    cmd: preempt figure fig3a_mjp_reactive --out paper_figures/fig3a_mjp_reactive
      --makespan metrics/makespan.json
    deps:
      - metrics/makespan.json
      - src/preempt/figures/chains.py
      - src/preempt/makespan/chains.py
      - src/preempt/makespan/spec.py
      - src/preempt/figures/command.py
      - src/preempt/figures/style.py
    params:
      - figures
    outs:
      - paper_figures/fig3a_mjp_reactive.dot:
          cache: false
      - paper_figures/fig3a_mjp_reactive.png:
          cache: false
      - paper_figures/fig3a_mjp_reactive.pdf:
          cache: false

  fig3b_mjp_preemptive:
    cmd: preempt figure fig3b_mjp_preemptive --out paper_figures/fig3b_mjp_preemptive
      --makespan metrics/makespan.json
    deps:
      - metrics/makespan.json
      - src/preempt/figures/chains.py
      - src/preempt/makespan/chains.py
      - src/preempt/makespan/spec.py
      - src/preempt/figures/command.py
      - src/preempt/figures/style.py
    params:
      - figures
    outs:
      - paper_figures/fig3b_mjp_preemptive.dot:
          cache: false
      - paper_figures/fig3b_mjp_preemptive.png:
          cache: false
      - paper_figures/fig3b_mjp_preemptive.pdf:
          cache: false

  fig2c_timeline:
    cmd: preempt figure fig2c_timeline --out paper_figures/fig2c_timeline
      --store data/store
    deps:
      - data/store
      - src/preempt/figures/timeline.py
      - src/preempt/figures/episodes.py
      - src/preempt/data/episodes.py
      - src/preempt/figures/command.py
      - src/preempt/figures/style.py
    params:
      - figures
      - stats.time_source
      - stats.sd_ddof
      - data.sample_period_s
    outs:
      - paper_figures/fig2c_timeline.png:
          cache: false
      - paper_figures/fig2c_timeline.pdf:
          cache: false

  # Runs once stage detect has written metrics/detect.json (needs a trained model for the
  # reactive column; the authors' recorded-detector column needs none).
  fig2d_timing_confusion:
    cmd: preempt figure fig2d_timing_confusion --out paper_figures/fig2d_timing_confusion
      --detect metrics/detect.json
    deps:
      - metrics/detect.json
      - src/preempt/figures/timing_confusion.py
      - src/preempt/figures/command.py
      - src/preempt/figures/style.py
    params:
      - figures
    outs:
      - paper_figures/fig2d_timing_confusion.png:
          cache: false
      - paper_figures/fig2d_timing_confusion.pdf:
          cache: false

  fig5abc_detector_traces:
    cmd: preempt figure fig5abc_detector_traces --out paper_figures/fig5abc_detector_traces
      --store data/store
    deps:
      - data/store
      - src/preempt/figures/detector_traces.py
      - src/preempt/figures/command.py
      - src/preempt/figures/style.py
    params:
      - figures
      - data.detector.decision_threshold
    outs:
      - paper_figures/fig5abc_detector_traces.png:
          cache: false
      - paper_figures/fig5abc_detector_traces.pdf:
          cache: false

  fig5d_makespan_histogram:
    cmd: preempt figure fig5d_makespan_histogram --out paper_figures/fig5d_makespan_histogram
      --store data/store
    deps:
      - data/store
      - src/preempt/figures/histogram.py
      - src/preempt/figures/episodes.py
      - src/preempt/data/episodes.py
      - src/preempt/figures/command.py
      - src/preempt/figures/style.py
    params:
      - figures
      - stats.time_source
      - stats.sd_ddof
      - data.sample_period_s
    outs:
      - paper_figures/fig5d_makespan_histogram.png:
          cache: false
      - paper_figures/fig5d_makespan_histogram.pdf:
          cache: false

  fig4b_network:
    cmd: preempt figure fig4b_network --out paper_figures/fig4b_network
    deps:
      - src/preempt/figures/network.py
      - src/preempt/models/fcn.py
      - src/preempt/models/base.py
      - src/preempt/models/__init__.py
      - src/preempt/figures/command.py
      - src/preempt/figures/style.py
    params:
      - figures
      - model
      - data.window
    outs:
      - paper_figures/fig4b_network.png:
          cache: false
      - paper_figures/fig4b_network.pdf:
          cache: false

  fig4c_behavior_tree:
    cmd: preempt figure fig4c_behavior_tree --out paper_figures/fig4c_behavior_tree
    deps:
      - src/preempt/figures/behavior_tree.py
      - src/preempt/bt/tree.py
      - src/preempt/bt/behaviours.py
      - src/preempt/bt/expression.py
      - src/preempt/bt/render.py
      - src/preempt/figures/command.py
      - src/preempt/figures/style.py
    params:
      - figures
    outs:
      - paper_figures/fig4c_behavior_tree.dot:
          cache: false
      - paper_figures/fig4c_behavior_tree.png:
          cache: false
      - paper_figures/fig4c_behavior_tree.pdf:
          cache: false

  fig6_sweep:
    cmd: preempt figure fig6_sweep --out paper_figures/fig6_sweep
      --sweep metrics/makespan_sweep.csv
    deps:
      - metrics/makespan_sweep.csv
      - src/preempt/figures/sweep.py
      - src/preempt/figures/command.py
      - src/preempt/figures/style.py
    params:
      - figures
    outs:
      - paper_figures/fig6_sweep.png:
          cache: false
      - paper_figures/fig6_sweep.pdf:
          cache: false

  # Beyond the paper: the adoption decision as reactive attempts accumulate. Runs once
  # stage detect has our detector's per-attempt decisions (needs a trained model).
  fig_adoption_decision:
    cmd: preempt figure fig_adoption_decision --out paper_figures/fig_adoption_decision
      --decisions metrics/detect_decisions.csv
    deps:
      - metrics/detect_decisions.csv
      - src/preempt/figures/adoption.py
      - src/preempt/makespan/decision.py
      - src/preempt/makespan/formulas.py
      - src/preempt/figures/command.py
      - src/preempt/figures/style.py
    params:
      - figures
      - seed
    outs:
      - paper_figures/fig_adoption_decision.png:
          cache: false
      - paper_figures/fig_adoption_decision.pdf:
          cache: false
