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

  # The makespan model: closed forms derived from the chains of Fig. 3, checked against
  # Eq. 9 / Eq. 1 as printed; the Fig. 6 sweep table. The predictor's operating point is a
  # placeholder (params makespan.predictor_placeholder) until `detect` feeds
  # --operating-point.
  makespan:
    cmd: preempt makespan stage --stats metrics/experiment_stats.json --params params.yaml
      --fragment metrics/results/makespan.json --metrics metrics/makespan.json
      --sweep metrics/makespan_sweep.csv
    deps:
      - metrics/experiment_stats.json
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
      metrics/results/sim_calibration.json
      --json paper_figures/results.json --md paper_figures/results.md
      --metrics paper_figures/metrics.json
    deps:
      - metrics/results/experiment_stats.json
      - metrics/results/makespan.json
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
