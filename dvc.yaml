# The pipeline: raw CSV -> validate -> Parquet store -> statistics -> ... -> results table.
# Each stage runs one `preempt` subcommand; paths are named here and nowhere else.
stages:
  # PREEMPT_DATA_MIRROR (a local copy of the archive) is deliberately not a dependency:
  # mirror and upstream are byte-identical, which the committed manifest verifies per file.
  fetch:
    cmd: preempt fetch --params params.yaml --out data/raw
    deps: [data/checksums/Preemptive-BT_WRS-Bearing-Data-9775c73a49cce6b34b6e54ccdb9a4bd34c8cae01.SHA256SUMS,
        src/preempt/__init__.py, src/preempt/config.py, src/preempt/errors.py,
        src/preempt/io.py, src/preempt/outpaths.py, src/preempt/paths.py,
        src/preempt/schema.py, src/preempt/stages/__init__.py, src/preempt/stages/fetch.py,
        src/preempt/data/__init__.py, src/preempt/data/fetch.py]
    params: [data.source]
    outs: [data/raw]

  # conf/dataset: real (data/raw -> data/store) or `-S dataset=sim` (collect's and
  # sim_closed_loop's attempts -> data/sim/store); every stage reads ${dataset.store}.
  preprocess:
    cmd: preempt preprocess --raw ${dataset.raw} ${dataset.preemptive_raw} --params params.yaml
      --out ${dataset.store}
    deps: ["${dataset.raw}", "${dataset.preemptive_raw}", src/preempt/__init__.py,
        src/preempt/columns.py, src/preempt/config.py, src/preempt/errors.py,
        src/preempt/io.py, src/preempt/numfmt.py, src/preempt/outpaths.py,
        src/preempt/paths.py, src/preempt/schema.py, src/preempt/stages/__init__.py,
        src/preempt/stages/_defaults.py, src/preempt/stages/arguments.py,
        src/preempt/stages/preprocess.py, src/preempt/data/__init__.py,
        src/preempt/data/contact.py, src/preempt/data/preprocess.py,
        src/preempt/data/store.py, src/preempt/data/validate.py,
        src/preempt/stages/validate.py]
    params: [data.experiments, data.contact, data.detector, data.preprocess]
    outs: ["${dataset.store}"]

  experiment_stats:
    cmd: preempt experiment_stats --store ${dataset.store} --params params.yaml
      --out metrics/experiment_stats.json
    deps: ["${dataset.store}", src/preempt/__init__.py, src/preempt/analysis,
        src/preempt/columns.py, src/preempt/config.py, src/preempt/data,
        src/preempt/errors.py, src/preempt/io.py, src/preempt/outpaths.py,
        src/preempt/paths.py, src/preempt/schema.py, src/preempt/stages/__init__.py,
        src/preempt/stages/experiment_stats.py]
    params: [data.sample_period_s, stats, seed]
    outs: [{metrics/experiment_stats.json: {cache: false}}]

  # The FCN failure predictor (`-S model=gru`, `-S train=ci` for others; a rerun resumes
  # from models/.work/train). zoo_train@paper_fcn copies it when it is the zoo's (0044).
  train:
    cmd: preempt train --store ${dataset.store} --params params.yaml --out models/train
      --work-dir models/.work/train --metrics metrics/train.json --live-dir metrics/train_live
      --timings metrics/timings/train.json
    deps: ["${dataset.store}", src/preempt/__init__.py, src/preempt/columns.py,
        src/preempt/config.py, src/preempt/errors.py, src/preempt/io.py, src/preempt/log.py,
        src/preempt/paths.py, src/preempt/progress.py, src/preempt/readers.py,
        src/preempt/schema.py, src/preempt/timings.py, src/preempt/stages/__init__.py,
        src/preempt/stages/train.py, src/preempt/training/__init__.py,
        src/preempt/training/data.py, src/preempt/training/epoch_log.py,
        src/preempt/training/fit.py, src/preempt/training/module.py,
        src/preempt/training/run.py, src/preempt/models, src/preempt/data/__init__.py,
        src/preempt/data/index.py, src/preempt/data/store.py]
    params: [model, train, data.window, seed]
    outs: [models/train, {models/.work/train: {persist: true}},
        {metrics/train.json: {cache: false}},
        {metrics/train_live/metrics.json: {cache: false}}]
    plots:
      - metrics/train_live/plots/metrics:
          cache: false
          x: step

  # The training ablation (conf/ablation): one Hydra sweep of the train stage's module over
  # arms x seeds, each job's export to models/ablation; the jobs compose conf/ (conf deps).
  ablation:
    cmd: preempt ablation --store ${dataset.store} --params params.yaml --runs models/ablation
      --work-dir models/.work/ablation --timings metrics/timings/ablation.json
    deps: ["${dataset.store}", src/preempt/__init__.py, src/preempt/columns.py,
        src/preempt/config.py, src/preempt/errors.py, src/preempt/io.py, src/preempt/log.py,
        src/preempt/paths.py, src/preempt/progress.py, src/preempt/readers.py,
        src/preempt/schema.py, src/preempt/timings.py, src/preempt/stages/__init__.py,
        src/preempt/stages/ablation.py, src/preempt/stages/train.py,
        src/preempt/training/__init__.py, src/preempt/training/data.py,
        src/preempt/training/epoch_log.py, src/preempt/training/fit.py,
        src/preempt/training/module.py, src/preempt/training/run.py, src/preempt/models,
        src/preempt/data/__init__.py, src/preempt/data/index.py, src/preempt/data/store.py,
        conf/ablation, conf/model/paper_fcn.yaml, conf/model/khanna_fcn.yaml,
        conf/train/paper.yaml, conf/hydra/launcher/joblib_local.yaml]
    params: [ablation.name, ablation.arms, ablation.seeds, ablation.n_jobs,
        ablation.threads, ablation.max_attempts, ablation.val_fraction, ablation.stream,
        ablation.windows, data.window]
    outs: [models/ablation, {models/.work/ablation: {persist: true}}]

  # Each job's model with the paper's rule on its validation attempts (mean ± SD, paired).
  ablation_eval:
    cmd: preempt ablation_eval --store ${dataset.store} --params params.yaml
      --runs models/ablation --out metrics/ablation
    deps: ["${dataset.store}", models/ablation, src/preempt/__init__.py,
        src/preempt/analysis, src/preempt/columns.py, src/preempt/config.py,
        src/preempt/data, src/preempt/detect, src/preempt/errors.py, src/preempt/io.py,
        src/preempt/makespan, src/preempt/models, src/preempt/numfmt.py,
        src/preempt/outpaths.py, src/preempt/paths.py, src/preempt/progress.py,
        src/preempt/readers.py, src/preempt/schema.py, src/preempt/stages/__init__.py,
        src/preempt/stages/_inputs.py, src/preempt/stages/ablation_eval.py,
        src/preempt/training]
    params: [ablation.name, ablation.compare, detect.threshold, detect.inclusive,
        detect.window, detect.start, detect.start_offset_samples, detect.experiment,
        stats.time_source, data.window, data.sample_period_s]
    outs: [{metrics/ablation/summary.csv: {cache: false}},
        {metrics/ablation/summary.md: {cache: false}},
        {metrics/ablation/summary.json: {cache: false}},
        {metrics/ablation/comparison.json: {cache: false}}]

  # Closed forms from Fig. 3's chains against Eq. 9 / Eq. 1; the Fig. 6 sweep around detect.
  makespan:
    cmd: preempt makespan stage --stats metrics/experiment_stats.json --params params.yaml
      --operating-point metrics/detect_operating_point.json --metrics metrics/makespan.json
      --sweep metrics/makespan_sweep.csv --headline metrics/makespan_headline.json
    deps: [metrics/experiment_stats.json, metrics/detect_operating_point.json,
        src/preempt/__init__.py, src/preempt/analysis, src/preempt/columns.py,
        src/preempt/config.py, src/preempt/errors.py, src/preempt/figures,
        src/preempt/io.py, src/preempt/makespan, src/preempt/numfmt.py,
        src/preempt/outpaths.py, src/preempt/paths.py, src/preempt/readers.py,
        src/preempt/schema.py, src/preempt/stages/__init__.py, src/preempt/stages/_help.py,
        src/preempt/stages/_makespan_calc.py, src/preempt/stages/arguments.py,
        src/preempt/stages/makespan.py, src/preempt/yamlio.py]
    params: [makespan]
    outs: [{metrics/makespan_sweep.csv: {cache: false}},
        {metrics/makespan.json: {cache: false}}]
    metrics: [{metrics/makespan_headline.json: {cache: false}}]

  # The trained detector with the paper's rule on the held-out reactive experiment; the
  # authors' recorded detector on the preemptive one; Eq. 1 from our confusion matrix.
  detect:
    cmd: preempt detect --store ${dataset.store} --model models/train/model.pt --params params.yaml
      --experiment-stats metrics/experiment_stats.json --out metrics/detect.json
      --decisions metrics/detect_decisions.csv
      --operating-point metrics/detect_operating_point.json --no-progress
      --headline metrics/detect_headline.json
    deps: ["${dataset.store}", models/train, metrics/experiment_stats.json,
        src/preempt/__init__.py, src/preempt/analysis, src/preempt/columns.py,
        src/preempt/config.py, src/preempt/data, src/preempt/detect, src/preempt/errors.py,
        src/preempt/io.py, src/preempt/makespan, src/preempt/models, src/preempt/numfmt.py,
        src/preempt/outpaths.py, src/preempt/paths.py, src/preempt/readers.py,
        src/preempt/schema.py, src/preempt/stages/__init__.py,
        src/preempt/stages/_inputs.py, src/preempt/stages/detect.py]
    params: [detect, data.window, data.sample_period_s, stats.time_source, seed]
    outs: [{metrics/detect_decisions.csv: {cache: false}},
        {metrics/detect_operating_point.json: {cache: false}},
        {metrics/detect.json: {cache: false}}]
    metrics: [{metrics/detect_headline.json: {cache: false}}]

  # The model zoo: each model trained with its budget (zoo.budgets). zoo_train@paper_fcn
  # copies train's fit where it is the same training (`twin`: flags and deps; 0044).
  zoo_train:
    foreach:
      paper_fcn: {twin: --train-dir models/train --train-metrics metrics/train.json --train-live
          metrics/train_live, fit: models/train, metrics: metrics/train.json, live: metrics/train_live}
      khanna_fcn: &no_twin {twin: "", fit: src/preempt/training/reuse.py,
        metrics: src/preempt/training/reuse.py, live: src/preempt/training/reuse.py}
      gru: *no_twin
      transformer: *no_twin
      minirocket: *no_twin
    do:
      cmd: preempt zoo_train ${key} --store ${dataset.store} --params params.yaml
        --out models/zoo_train/${key} --metrics metrics/zoo_train/${key}.json --no-progress
        --live-dir metrics/zoo_train/${key}_live --timings metrics/timings/zoo_train@${key}.json
        ${item.twin}
      deps: ["${dataset.store}", "conf/model/${key}.yaml", "${item.fit}", "${item.metrics}",
          "${item.live}", src/preempt/__init__.py, src/preempt/columns.py,
          src/preempt/config.py, src/preempt/errors.py, src/preempt/io.py,
          src/preempt/paths.py, src/preempt/progress.py, src/preempt/readers.py,
          src/preempt/schema.py, src/preempt/timings.py, src/preempt/stages/__init__.py,
          src/preempt/stages/zoo_train.py, src/preempt/training/__init__.py,
          src/preempt/training/data.py, src/preempt/training/epoch_log.py,
          src/preempt/training/fit.py, src/preempt/training/module.py,
          src/preempt/training/reuse.py, src/preempt/training/run.py,
          src/preempt/training/zoo_params.py, src/preempt/models,
          src/preempt/data/__init__.py, src/preempt/data/index.py, src/preempt/data/store.py]
      params: [zoo.models, "zoo.budgets.${key}", zoo.train, data.window, seed]
      outs: ["models/zoo_train/${key}", {"metrics/zoo_train/${key}.json": {cache: false}},
          {"metrics/zoo_train/${key}_live": {cache: false}}]

  # K-fold cross-fitting (docs/crossfit.md): fold models without their fold and the plan;
  # zoo.crossfit.budget {} trains each fold as the zoo trains the model.
  crossfit:
    foreach: [paper_fcn, khanna_fcn, gru, transformer, minirocket]
    do:
      cmd: preempt crossfit ${item} --store ${dataset.store} --params params.yaml
        --out models/crossfit/${item} --work-dir models/.work/crossfit/${item}
        --timings metrics/timings/crossfit@${item}.json --no-progress
      deps: ["${dataset.store}", "conf/model/${item}.yaml", src/preempt/__init__.py,
          src/preempt/columns.py, src/preempt/config.py, src/preempt/errors.py,
          src/preempt/io.py, src/preempt/outpaths.py, src/preempt/paths.py,
          src/preempt/progress.py, src/preempt/readers.py, src/preempt/schema.py,
          src/preempt/timings.py, src/preempt/stages/__init__.py,
          src/preempt/stages/crossfit.py, src/preempt/training/__init__.py,
          src/preempt/training/crossfit.py, src/preempt/training/data.py,
          src/preempt/training/epoch_log.py, src/preempt/training/fit.py,
          src/preempt/training/module.py, src/preempt/training/zoo_params.py,
          src/preempt/models, src/preempt/data/__init__.py, src/preempt/data/folds.py,
          src/preempt/data/index.py, src/preempt/data/store.py]
      params: [zoo.models, zoo.budgets, zoo.crossfit.folds, zoo.crossfit.seed,
          zoo.crossfit.max_attempts, zoo.crossfit.refit, zoo.crossfit.budget, zoo.train,
          data.window, data.sample_period_s, seed]
      outs: ["models/crossfit/${item}", {"models/.work/crossfit/${item}": {persist: true}}]

  # The out-of-fold traces of crossfit@NAME's fold models, calibration fitted on them.
  crossfit_eval:
    foreach: [paper_fcn, khanna_fcn, gru, transformer, minirocket]
    do:
      cmd: preempt crossfit_eval ${item} --store ${dataset.store} --params params.yaml
        --models models/crossfit/${item} --traces metrics/crossfit/${item}_oof.npz
        --metrics metrics/crossfit/${item}.json
      deps: ["${dataset.store}", "models/crossfit/${item}", src/preempt/__init__.py,
          src/preempt/analysis, src/preempt/columns.py, src/preempt/config.py,
          src/preempt/data, src/preempt/detect, src/preempt/errors.py, src/preempt/io.py,
          src/preempt/makespan, src/preempt/models, src/preempt/numfmt.py,
          src/preempt/outpaths.py, src/preempt/paths.py, src/preempt/readers.py,
          src/preempt/schema.py, src/preempt/stages/__init__.py,
          src/preempt/stages/crossfit_eval.py, src/preempt/training]
      params: [zoo.crossfit, data.window, data.sample_period_s, detect, stats.time_source]
      outs: ["metrics/crossfit/${item}_oof.npz",
          {"metrics/crossfit/${item}.json": {cache: false}}]

  # Issue 17's extra data: crossfit@NAME's folds, each also on the preemptive completed attempts.
  crossfit_extra:
    foreach: [khanna_fcn]
    do:
      cmd: preempt crossfit_extra ${item} --store ${dataset.store} --params params.yaml
        --base-models models/crossfit/${item} --out models/crossfit_extra/${item}
        --work-dir models/.work/crossfit_extra/${item}
        --timings metrics/timings/crossfit_extra@${item}.json --no-progress
      deps: ["${dataset.store}", "models/crossfit/${item}", "conf/model/${item}.yaml",
          src/preempt/__init__.py, src/preempt/columns.py, src/preempt/config.py,
          src/preempt/errors.py, src/preempt/io.py, src/preempt/outpaths.py,
          src/preempt/paths.py, src/preempt/progress.py, src/preempt/readers.py,
          src/preempt/schema.py, src/preempt/timings.py, src/preempt/stages/__init__.py,
          src/preempt/stages/crossfit.py, src/preempt/stages/crossfit_extra.py,
          src/preempt/training/__init__.py, src/preempt/training/crossfit.py,
          src/preempt/training/data.py, src/preempt/training/epoch_log.py,
          src/preempt/training/extra_data.py, src/preempt/training/fit.py,
          src/preempt/training/module.py, src/preempt/training/zoo_params.py,
          src/preempt/models, src/preempt/data/__init__.py, src/preempt/data/folds.py,
          src/preempt/data/index.py, src/preempt/data/store.py]
      params: [zoo.models, zoo.budgets, zoo.crossfit.folds, zoo.crossfit.seed,
          zoo.crossfit.max_attempts, zoo.crossfit.budget, zoo.train, data.window,
          data.sample_period_s, detect.recorded_experiment, seed]
      outs: ["models/crossfit_extra/${item}",
          {"models/.work/crossfit_extra/${item}": {persist: true}}]

  # Issue 17's pretraining: NAME fitted on collect's attempts starts each crossfit@NAME fold.
  crossfit_pretrain:
    foreach: [khanna_fcn]
    do:
      cmd: preempt crossfit_pretrain ${item} --store ${dataset.store} --params params.yaml
        --sim-raw data/sim/raw --base-models models/crossfit/${item}
        --out models/crossfit_pretrain/${item} --work-dir models/.work/crossfit_pretrain/${item}
        --timings metrics/timings/crossfit_pretrain@${item}.json --no-progress
      deps: ["${dataset.store}", data/sim/raw, "models/crossfit/${item}",
          "conf/model/${item}.yaml", src/preempt/__init__.py, src/preempt/columns.py,
          src/preempt/config.py, src/preempt/errors.py, src/preempt/io.py,
          src/preempt/outpaths.py, src/preempt/paths.py, src/preempt/progress.py,
          src/preempt/readers.py, src/preempt/schema.py, src/preempt/timings.py,
          src/preempt/stages/__init__.py, src/preempt/stages/crossfit.py,
          src/preempt/stages/crossfit_extra.py, src/preempt/stages/crossfit_pretrain.py,
          src/preempt/training/__init__.py, src/preempt/training/crossfit.py,
          src/preempt/training/data.py, src/preempt/training/epoch_log.py,
          src/preempt/training/extra_data.py, src/preempt/training/fit.py,
          src/preempt/training/module.py, src/preempt/training/pretrain.py,
          src/preempt/training/zoo_params.py, src/preempt/models,
          src/preempt/data/__init__.py, src/preempt/data/contact.py,
          src/preempt/data/folds.py, src/preempt/data/index.py,
          src/preempt/data/preprocess.py, src/preempt/data/store.py,
          src/preempt/data/validate.py]
      params: [zoo.models, zoo.budgets, zoo.crossfit.folds, zoo.crossfit.seed,
          zoo.crossfit.max_attempts, zoo.crossfit.budget, zoo.train, data.window,
          data.experiments, data.contact, data.detector, data.sample_period_s, seed]
      outs: ["models/crossfit_pretrain/${item}",
          {"models/.work/crossfit_pretrain/${item}": {persist: true}}]

  # Each arm against the plain cross-fit, paired with the paper's rule (evaluation).
  crossfit_extra_eval:
    foreach: [khanna_fcn]
    do:
      cmd: preempt crossfit_extra_eval ${item} --store ${dataset.store} --params params.yaml
        --base-models models/crossfit/${item} --base-traces metrics/crossfit/${item}_oof.npz
        --models models/crossfit_extra/${item} --traces metrics/crossfit_extra/${item}_oof.npz
        --metrics metrics/crossfit_extra/${item}.json
      deps: ["${dataset.store}", "models/crossfit/${item}", "metrics/crossfit/${item}_oof.npz",
          "models/crossfit_extra/${item}", src/preempt/__init__.py, src/preempt/analysis,
          src/preempt/columns.py, src/preempt/config.py, src/preempt/data, src/preempt/detect,
          src/preempt/errors.py, src/preempt/io.py, src/preempt/makespan, src/preempt/models,
          src/preempt/numfmt.py, src/preempt/outpaths.py, src/preempt/paths.py,
          src/preempt/readers.py, src/preempt/schema.py, src/preempt/stages/__init__.py,
          src/preempt/stages/crossfit_eval.py, src/preempt/stages/crossfit_extra_eval.py,
          src/preempt/training]
      params: [zoo, data.window, data.sample_period_s, detect, stats.time_source, seed]
      outs: ["metrics/crossfit_extra/${item}_oof.npz",
          {"metrics/crossfit_extra/${item}.json": {cache: false}}]

  crossfit_pretrain_eval:
    foreach: [khanna_fcn]
    do:
      cmd: preempt crossfit_pretrain_eval ${item} --store ${dataset.store} --params params.yaml
        --base-models models/crossfit/${item} --base-traces metrics/crossfit/${item}_oof.npz
        --models models/crossfit_pretrain/${item}
        --traces metrics/crossfit_pretrain/${item}_oof.npz
        --metrics metrics/crossfit_pretrain/${item}.json
      deps: ["${dataset.store}", "models/crossfit/${item}", "metrics/crossfit/${item}_oof.npz",
          "models/crossfit_pretrain/${item}", src/preempt/__init__.py, src/preempt/analysis,
          src/preempt/columns.py, src/preempt/config.py, src/preempt/data, src/preempt/detect,
          src/preempt/errors.py, src/preempt/io.py, src/preempt/makespan, src/preempt/models,
          src/preempt/numfmt.py, src/preempt/outpaths.py, src/preempt/paths.py,
          src/preempt/readers.py, src/preempt/schema.py, src/preempt/stages/__init__.py,
          src/preempt/stages/crossfit_eval.py, src/preempt/stages/crossfit_extra_eval.py,
          src/preempt/stages/crossfit_pretrain_eval.py, src/preempt/training]
      params: [zoo, data.window, data.sample_period_s, detect, stats.time_source, seed]
      outs: ["metrics/crossfit_pretrain/${item}_oof.npz",
          {"metrics/crossfit_pretrain/${item}.json": {cache: false}}]

  # Every zoo model and cross-fit (NAME@ensemble, @refit); rules chosen on training only.
  zoo:
    cmd: preempt zoo --store ${dataset.store} --params params.yaml --zoo-dir models/zoo_train
      --crossfit-dir models/crossfit --crossfit-traces metrics/crossfit
      --experiment-stats metrics/experiment_stats.json --out metrics/zoo.json
      --table metrics/zoo.csv --curves metrics/zoo_curves.json
      --timings metrics/timings/zoo.json --no-progress
    deps: ["${dataset.store}", models/zoo_train/paper_fcn, models/zoo_train/khanna_fcn,
        models/zoo_train/gru, models/zoo_train/transformer, models/zoo_train/minirocket,
        models/crossfit/paper_fcn, models/crossfit/khanna_fcn, models/crossfit/gru,
        models/crossfit/transformer, models/crossfit/minirocket,
        metrics/crossfit/paper_fcn_oof.npz, metrics/crossfit/khanna_fcn_oof.npz,
        metrics/crossfit/gru_oof.npz, metrics/crossfit/transformer_oof.npz,
        metrics/crossfit/minirocket_oof.npz, conf/model, metrics/experiment_stats.json,
        src/preempt/__init__.py, src/preempt/analysis, src/preempt/columns.py,
        src/preempt/config.py, src/preempt/data, src/preempt/detect, src/preempt/errors.py,
        src/preempt/io.py, src/preempt/makespan, src/preempt/models, src/preempt/numfmt.py,
        src/preempt/outpaths.py, src/preempt/paths.py, src/preempt/readers.py,
        src/preempt/schema.py, src/preempt/stages/__init__.py, src/preempt/stages/zoo.py,
        src/preempt/timings.py, src/preempt/training]
    params: [zoo, detect, data.window, data.sample_period_s, stats.time_source, seed]
    outs: [{metrics/zoo.csv: {cache: false}}, {metrics/zoo_curves.json: {cache: false}},
        {metrics/zoo.json: {cache: false}}]

  sim_calibration:
    cmd: preempt sim_calibration --params params.yaml --out metrics/sim
    deps: [src/preempt/__init__.py, src/preempt/bt/__init__.py,
        src/preempt/bt/behaviours.py, src/preempt/bt/expression.py, src/preempt/bt/fake.py,
        src/preempt/bt/robot.py, src/preempt/bt/runner.py, src/preempt/bt/tree.py,
        src/preempt/columns.py, src/preempt/config.py, src/preempt/errors.py,
        src/preempt/io.py, src/preempt/paths.py, src/preempt/progress.py,
        src/preempt/schema.py, src/preempt/sim/__init__.py, src/preempt/sim/attempt.py,
        src/preempt/sim/calibrate.py, src/preempt/sim/config.py, src/preempt/sim/render.py,
        src/preempt/sim/robot.py, src/preempt/sim/scene.py, src/preempt/sim/sensor.py,
        src/preempt/sim/states.py, src/preempt/stages/__init__.py,
        src/preempt/stages/sim_calibration.py]
    params: [sim, seed]
    outs: [{metrics/sim/calibration.csv: {cache: false}},
        {metrics/sim/calibration.json: {cache: false}}]

  # Simulated attempts of the behaviour tree in the dataset's layout (sim.collect).
  collect:
    cmd: preempt collect --params params.yaml --out data/sim/raw --summary metrics/sim/collect.json
    deps: [src/preempt/__init__.py, src/preempt/bt/__init__.py,
        src/preempt/bt/behaviours.py, src/preempt/bt/expression.py, src/preempt/bt/fake.py,
        src/preempt/bt/robot.py, src/preempt/bt/runner.py, src/preempt/bt/tree.py,
        src/preempt/columns.py, src/preempt/config.py, src/preempt/data/__init__.py,
        src/preempt/data/contact.py, src/preempt/detect/__init__.py,
        src/preempt/detect/incremental.py, src/preempt/detect/online.py,
        src/preempt/detect/rule.py, src/preempt/detect/scorer.py, src/preempt/errors.py,
        src/preempt/io.py, src/preempt/log.py, src/preempt/models, src/preempt/paths.py,
        src/preempt/progress.py, src/preempt/schema.py, src/preempt/sim/__init__.py,
        src/preempt/sim/collect.py, src/preempt/sim/config.py, src/preempt/sim/detector.py,
        src/preempt/sim/robot.py, src/preempt/sim/scene.py, src/preempt/sim/sensor.py,
        src/preempt/numfmt.py, src/preempt/stages/__init__.py,
        src/preempt/stages/arguments.py, src/preempt/stages/collect.py]
    params: [sim.timestep, sim.lateral_sd, sim.geometry, sim.drive, sim.sensor, sim.skill,
        sim.collect, data.experiments]
    outs: [data/sim/raw, {metrics/sim/collect.json: {cache: false}}]

  # The paper's validation in simulation: a detector trained on collect's attempts, then
  # both policies live (the preemptive episodes also as data/sim/preemptive_raw).
  sim_closed_loop:
    cmd: preempt sim_closed_loop --params params.yaml --raw data/sim/raw
      --model-dir data/sim/detector --out metrics/sim/closed_loop.json
      --timings metrics/timings/sim_closed_loop.json
      --episodes metrics/sim/closed_loop_episodes.csv
      --attempts metrics/sim/closed_loop_attempts.csv --preemptive-raw data/sim/preemptive_raw
    deps: [data/sim/raw, src/preempt/__init__.py, src/preempt/bt/__init__.py,
        src/preempt/bt/behaviours.py, src/preempt/bt/expression.py, src/preempt/bt/fake.py,
        src/preempt/bt/robot.py, src/preempt/bt/runner.py, src/preempt/bt/tree.py,
        src/preempt/columns.py, src/preempt/config.py, src/preempt/data/__init__.py,
        src/preempt/data/contact.py, src/preempt/data/episodes.py,
        src/preempt/data/index.py, src/preempt/data/preprocess.py,
        src/preempt/data/store.py, src/preempt/data/validate.py,
        src/preempt/detect/__init__.py, src/preempt/detect/confusion.py,
        src/preempt/detect/incremental.py, src/preempt/detect/online.py,
        src/preempt/detect/rule.py, src/preempt/detect/scorer.py, src/preempt/errors.py,
        src/preempt/io.py, src/preempt/makespan/__init__.py,
        src/preempt/makespan/formulas.py, src/preempt/makespan/measured.py,
        src/preempt/makespan/params.py, src/preempt/numfmt.py, src/preempt/models,
        src/preempt/paths.py, src/preempt/progress.py, src/preempt/readers.py,
        src/preempt/schema.py, src/preempt/sim/__init__.py, src/preempt/sim/closed_loop.py,
        src/preempt/sim/collect.py, src/preempt/sim/config.py, src/preempt/sim/detector.py,
        src/preempt/sim/robot.py, src/preempt/sim/scene.py, src/preempt/sim/sensor.py,
        src/preempt/stages/__init__.py, src/preempt/stages/sim_closed_loop.py,
        src/preempt/timings.py, src/preempt/training/__init__.py,
        src/preempt/training/data.py, src/preempt/training/epoch_log.py,
        src/preempt/training/fit.py, src/preempt/training/module.py]
    # its detector's own model and training: sim.closed_loop.model / .train
    params: [sim, detect, data.window, data.contact, data.experiments, seed]
    outs: [data/sim/detector, data/sim/preemptive_raw,
        {metrics/sim/closed_loop_episodes.csv: {cache: false}},
        {metrics/sim/closed_loop_attempts.csv: {cache: false}},
        {metrics/sim/closed_loop.json: {cache: false}}]

  report:
    cmd: preempt report --input experiment_stats=metrics/experiment_stats.json
      --input ablation_summary=metrics/ablation/summary.json
      --input ablation_comparison=metrics/ablation/comparison.json
      --input detect=metrics/detect.json --input zoo=metrics/zoo.json
      --input sim_calibration=metrics/sim/calibration.json
      --input sim_closed_loop=metrics/sim/closed_loop.json
      --input makespan=metrics/makespan.json
      --input crossfit=metrics/crossfit/paper_fcn.json
      --input crossfit_khanna_fcn=metrics/crossfit/khanna_fcn.json
      --input crossfit_gru=metrics/crossfit/gru.json
      --input crossfit_transformer=metrics/crossfit/transformer.json
      --input crossfit_minirocket=metrics/crossfit/minirocket.json
      --input extra_data=metrics/crossfit_extra/khanna_fcn.json
      --input pretrain=metrics/crossfit_pretrain/khanna_fcn.json
      --params params.yaml
      --json paper_figures/results.json --md paper_figures/results.md
      --metrics paper_figures/metrics.json --headline paper_figures/headline.json
    deps: [metrics/experiment_stats.json, metrics/ablation/summary.json,
        metrics/ablation/comparison.json, metrics/makespan.json, metrics/detect.json,
        metrics/zoo.json, metrics/sim/calibration.json, metrics/sim/closed_loop.json,
        metrics/crossfit/paper_fcn.json, metrics/crossfit/khanna_fcn.json,
        metrics/crossfit/gru.json, metrics/crossfit/transformer.json,
        metrics/crossfit/minirocket.json, metrics/crossfit_extra/khanna_fcn.json,
        metrics/crossfit_pretrain/khanna_fcn.json, conf/model/paper_fcn.yaml,
        src/preempt/__init__.py, src/preempt/analysis, src/preempt/columns.py,
        src/preempt/config.py, src/preempt/errors.py, src/preempt/io.py,
        src/preempt/makespan, src/preempt/models, src/preempt/numfmt.py,
        src/preempt/outpaths.py, src/preempt/paper.py, src/preempt/paths.py,
        src/preempt/readers.py, src/preempt/report, src/preempt/schema.py,
        src/preempt/stages/__init__.py, src/preempt/stages/report.py, src/preempt/training]
    params: [data.window, ablation.name, ablation.max_attempts, ablation.val_fraction,
        ablation.stream.max_epochs, ablation.windows.max_epochs, sim.lateral_sd,
        zoo.crossfit.budget]
    # the headline numbers only, so that `dvc metrics show` fits in a terminal
    metrics: [{paper_figures/headline.json: {cache: false}}]
    outs: [{paper_figures/results.md: {cache: false}},
        {paper_figures/results.json: {cache: false}},
        {paper_figures/metrics.json: {cache: false}}]

  # Paper figures, one stage each: its files and params, and src/preempt as one folder
  # (decision 0041); edit preempt.figures.registry, then `preempt figure_stages`.
  # ---- figure stages: generated from preempt.figures.registry by `preempt figure_stages` ----
  fig1_sequence:
    cmd: preempt figure fig1_sequence --out paper_figures/fig1_sequence --params params.yaml
    deps: [src/preempt]
    params: [figures, sim, seed]
    outs: [{paper_figures/fig1_sequence.png: {cache: false}},
      {paper_figures/fig1_sequence.pdf: {cache: false}}]
  fig2a_mdp_reactive:
    cmd: preempt figure fig2a_mdp_reactive --out paper_figures/fig2a_mdp_reactive
      --params params.yaml --input makespan=metrics/makespan.json
    deps: [metrics/makespan.json, src/preempt]
    params: [figures]
    outs: [{paper_figures/fig2a_mdp_reactive.dot: {cache: false}},
      {paper_figures/fig2a_mdp_reactive.png: {cache: false}},
      {paper_figures/fig2a_mdp_reactive.pdf: {cache: false}}]
  fig2b_mdp_preemptive:
    cmd: preempt figure fig2b_mdp_preemptive --out paper_figures/fig2b_mdp_preemptive
      --params params.yaml --input makespan=metrics/makespan.json
    deps: [metrics/makespan.json, src/preempt]
    params: [figures]
    outs: [{paper_figures/fig2b_mdp_preemptive.dot: {cache: false}},
      {paper_figures/fig2b_mdp_preemptive.png: {cache: false}},
      {paper_figures/fig2b_mdp_preemptive.pdf: {cache: false}}]
  fig2c_timeline:
    cmd: preempt figure fig2c_timeline --out paper_figures/fig2c_timeline --params params.yaml
      --input store=${dataset.store} --input decisions=metrics/detect_decisions.csv
    deps: ["${dataset.store}", metrics/detect_decisions.csv, src/preempt]
    params: [figures, stats.time_source, stats.sd_ddof, data.sample_period_s]
    outs: [{paper_figures/fig2c_timeline.png: {cache: false}},
      {paper_figures/fig2c_timeline.pdf: {cache: false}}]
  fig2d_timing_confusion:
    cmd: preempt figure fig2d_timing_confusion --out paper_figures/fig2d_timing_confusion
      --params params.yaml --input detect=metrics/detect.json
      --input decisions=metrics/detect_decisions.csv
    deps: [metrics/detect.json, metrics/detect_decisions.csv, src/preempt]
    params: [figures]
    outs: [{paper_figures/fig2d_timing_confusion.png: {cache: false}},
      {paper_figures/fig2d_timing_confusion.pdf: {cache: false}}]
  fig3a_mjp_reactive:
    cmd: preempt figure fig3a_mjp_reactive --out paper_figures/fig3a_mjp_reactive
      --params params.yaml --input makespan=metrics/makespan.json
    deps: [metrics/makespan.json, src/preempt]
    params: [figures]
    outs: [{paper_figures/fig3a_mjp_reactive.dot: {cache: false}},
      {paper_figures/fig3a_mjp_reactive.png: {cache: false}},
      {paper_figures/fig3a_mjp_reactive.pdf: {cache: false}}]
  fig3b_mjp_preemptive:
    cmd: preempt figure fig3b_mjp_preemptive --out paper_figures/fig3b_mjp_preemptive
      --params params.yaml --input makespan=metrics/makespan.json
    deps: [metrics/makespan.json, src/preempt]
    params: [figures]
    outs: [{paper_figures/fig3b_mjp_preemptive.dot: {cache: false}},
      {paper_figures/fig3b_mjp_preemptive.png: {cache: false}},
      {paper_figures/fig3b_mjp_preemptive.pdf: {cache: false}}]
  fig4a_setup:
    cmd: preempt figure fig4a_setup --out paper_figures/fig4a_setup --params params.yaml
    deps: [src/preempt]
    params: [figures, sim, seed]
    outs: [{paper_figures/fig4a_setup.png: {cache: false}},
      {paper_figures/fig4a_setup.pdf: {cache: false}}]
  fig4b_network:
    cmd: preempt figure fig4b_network --out paper_figures/fig4b_network --params params.yaml
    deps: [src/preempt]
    params: [figures, model, data.window]
    outs: [{paper_figures/fig4b_network.png: {cache: false}},
      {paper_figures/fig4b_network.pdf: {cache: false}}]
  fig4c_behavior_tree:
    cmd: preempt figure fig4c_behavior_tree --out paper_figures/fig4c_behavior_tree
      --params params.yaml
    deps: [src/preempt]
    params: [figures]
    outs: [{paper_figures/fig4c_behavior_tree.dot: {cache: false}},
      {paper_figures/fig4c_behavior_tree.png: {cache: false}},
      {paper_figures/fig4c_behavior_tree.pdf: {cache: false}}]
  fig5a_unclassified:
    cmd: preempt figure fig5a_unclassified --out paper_figures/fig5a_unclassified
      --params params.yaml --input store=${dataset.store} --input model=models/train
      --input decisions=metrics/detect_decisions.csv
    deps: ["${dataset.store}", models/train, metrics/detect_decisions.csv, src/preempt]
    params: [figures, detect, data.window, data.sample_period_s, stats.time_source]
    outs: [{paper_figures/fig5a_unclassified.png: {cache: false}},
      {paper_figures/fig5a_unclassified.pdf: {cache: false}}]
  fig5b_true_negative:
    cmd: preempt figure fig5b_true_negative --out paper_figures/fig5b_true_negative
      --params params.yaml --input store=${dataset.store} --input model=models/train
      --input decisions=metrics/detect_decisions.csv
    deps: ["${dataset.store}", models/train, metrics/detect_decisions.csv, src/preempt]
    params: [figures, detect, data.window, data.sample_period_s, stats.time_source]
    outs: [{paper_figures/fig5b_true_negative.png: {cache: false}},
      {paper_figures/fig5b_true_negative.pdf: {cache: false}}]
  fig5c_false_positive:
    cmd: preempt figure fig5c_false_positive --out paper_figures/fig5c_false_positive
      --params params.yaml --input store=${dataset.store} --input model=models/train
      --input decisions=metrics/detect_decisions.csv
    deps: ["${dataset.store}", models/train, metrics/detect_decisions.csv, src/preempt]
    params: [figures, detect, data.window, data.sample_period_s, stats.time_source]
    outs: [{paper_figures/fig5c_false_positive.png: {cache: false}},
      {paper_figures/fig5c_false_positive.pdf: {cache: false}}]
  fig5abc_detector_traces:
    cmd: preempt figure fig5abc_detector_traces --out paper_figures/fig5abc_detector_traces
      --params params.yaml --input store=${dataset.store}
    deps: ["${dataset.store}", src/preempt]
    params: [figures, data.detector.decision_threshold]
    outs: [{paper_figures/fig5abc_detector_traces.png: {cache: false}},
      {paper_figures/fig5abc_detector_traces.pdf: {cache: false}}]
  fig5d_makespan_histogram:
    cmd: preempt figure fig5d_makespan_histogram --out paper_figures/fig5d_makespan_histogram
      --params params.yaml --input store=${dataset.store}
      --input stats=metrics/experiment_stats.json
    deps: ["${dataset.store}", metrics/experiment_stats.json, src/preempt]
    params: [figures, stats.time_source, stats.sd_ddof, data.sample_period_s]
    outs: [{paper_figures/fig5d_makespan_histogram.png: {cache: false}},
      {paper_figures/fig5d_makespan_histogram.pdf: {cache: false}}]
  fig6_sweep:
    cmd: preempt figure fig6_sweep --out paper_figures/fig6_sweep --params params.yaml
      --input sweep=metrics/makespan_sweep.csv --input stats=metrics/experiment_stats.json
    deps: [metrics/makespan_sweep.csv, metrics/experiment_stats.json, src/preempt]
    params: [figures]
    outs: [{paper_figures/fig6_sweep.png: {cache: false}},
      {paper_figures/fig6_sweep.pdf: {cache: false}}]
  fig_training_curves:
    cmd: preempt figure fig_training_curves --out paper_figures/fig_training_curves
      --params params.yaml --input plots=metrics/train_live/plots/metrics
      --input train=metrics/train.json
    deps: [metrics/train_live/plots/metrics, metrics/train.json, src/preempt]
    params: [figures, train.monitor]
    outs: [{paper_figures/fig_training_curves.png: {cache: false}},
      {paper_figures/fig_training_curves.pdf: {cache: false}}]
  fig_ablation:
    cmd: preempt figure fig_ablation --out paper_figures/fig_ablation --params params.yaml
      --input summary=metrics/ablation/summary.json
      --input comparison=metrics/ablation/comparison.json
    deps: [metrics/ablation/summary.json, metrics/ablation/comparison.json, src/preempt]
    params: [figures]
    outs: [{paper_figures/fig_ablation.png: {cache: false}},
      {paper_figures/fig_ablation.pdf: {cache: false}}]
  fig_threshold:
    cmd: preempt figure fig_threshold --out paper_figures/fig_threshold --params params.yaml
      --input curves=metrics/zoo_curves.json --input zoo=metrics/zoo.json
      --input stats=metrics/experiment_stats.json --input detect=metrics/detect.json
    deps: [metrics/zoo_curves.json, metrics/zoo.json, metrics/experiment_stats.json,
      metrics/detect.json, src/preempt]
    params: [figures, data.sample_period_s]
    outs: [{paper_figures/fig_threshold.png: {cache: false}},
      {paper_figures/fig_threshold.pdf: {cache: false}}]
  fig_day_shift:
    cmd: preempt figure fig_day_shift --out paper_figures/fig_day_shift --params params.yaml
      --input zoo=metrics/zoo.json
    deps: [metrics/zoo.json, src/preempt]
    params: [figures]
    outs: [{paper_figures/fig_day_shift.png: {cache: false}},
      {paper_figures/fig_day_shift.pdf: {cache: false}}]
  fig_calibration:
    cmd: preempt figure fig_calibration --out paper_figures/fig_calibration --params params.yaml
      --input crossfit=metrics/crossfit/paper_fcn.json
      --input crossfit_khanna_fcn=metrics/crossfit/khanna_fcn.json
      --input crossfit_gru=metrics/crossfit/gru.json
      --input crossfit_transformer=metrics/crossfit/transformer.json
      --input crossfit_minirocket=metrics/crossfit/minirocket.json
    deps: [metrics/crossfit/paper_fcn.json, metrics/crossfit/khanna_fcn.json,
      metrics/crossfit/gru.json, metrics/crossfit/transformer.json,
      metrics/crossfit/minirocket.json, src/preempt]
    params: [figures]
    outs: [{paper_figures/fig_calibration.png: {cache: false}},
      {paper_figures/fig_calibration.pdf: {cache: false}}]
  fig_model_vs_experiment:
    cmd: preempt figure fig_model_vs_experiment --out paper_figures/fig_model_vs_experiment
      --params params.yaml --input detect=metrics/detect.json
    deps: [metrics/detect.json, src/preempt]
    params: [figures]
    outs: [{paper_figures/fig_model_vs_experiment.png: {cache: false}},
      {paper_figures/fig_model_vs_experiment.pdf: {cache: false}}]
  fig_eq1_erratum:
    cmd: preempt figure fig_eq1_erratum --out paper_figures/fig_eq1_erratum --params params.yaml
      --input sweep=metrics/makespan_sweep.csv
    deps: [metrics/makespan_sweep.csv, src/preempt]
    params: [figures]
    outs: [{paper_figures/fig_eq1_erratum.png: {cache: false}},
      {paper_figures/fig_eq1_erratum.pdf: {cache: false}}]
  fig_trajectories:
    cmd: preempt figure fig_trajectories --out paper_figures/fig_trajectories
      --params params.yaml --input store=${dataset.store} --input model=models/train
      --input decisions=metrics/detect_decisions.csv
    deps: ["${dataset.store}", models/train, metrics/detect_decisions.csv, src/preempt]
    params: [figures, detect, data.window, data.sample_period_s, stats.time_source,
      data.detector.decision_threshold]
    outs: [{paper_figures/fig_trajectories.png: {cache: false}},
      {paper_figures/fig_trajectories.pdf: {cache: false}}]
  fig_adoption_decision:
    cmd: preempt figure fig_adoption_decision --out paper_figures/fig_adoption_decision
      --params params.yaml --input decisions=metrics/detect_decisions.csv
    deps: [metrics/detect_decisions.csv, src/preempt]
    params: [figures, seed]
    outs: [{paper_figures/fig_adoption_decision.png: {cache: false}},
      {paper_figures/fig_adoption_decision.pdf: {cache: false}}]
  fig_sim_calibration:
    cmd: preempt figure fig_sim_calibration --out paper_figures/fig_sim_calibration
      --params params.yaml --input calibration=metrics/sim/calibration.json
      --input table=metrics/sim/calibration.csv
    deps: [metrics/sim/calibration.json, metrics/sim/calibration.csv, src/preempt]
    params: [figures, sim.lateral_sd]
    outs: [{paper_figures/fig_sim_calibration.png: {cache: false}},
      {paper_figures/fig_sim_calibration.pdf: {cache: false}}]
  fig_sim_closed_loop:
    cmd: preempt figure fig_sim_closed_loop --out paper_figures/fig_sim_closed_loop
      --params params.yaml --input episodes=metrics/sim/closed_loop_episodes.csv
      --input attempts=metrics/sim/closed_loop_attempts.csv
      --input metrics=metrics/sim/closed_loop.json
    deps: [metrics/sim/closed_loop_episodes.csv, metrics/sim/closed_loop_attempts.csv,
      metrics/sim/closed_loop.json, src/preempt]
    params: [figures, detect.threshold, stats.bootstrap_resamples, stats.confidence, seed]
    outs: [{paper_figures/fig_sim_closed_loop.png: {cache: false}},
      {paper_figures/fig_sim_closed_loop.pdf: {cache: false}}]

  # ---- end of the generated figure stages ----

# `dvc plots show` / `dvc plots diff` (HEAD against an experiment): the training curves the
# train stage's DVCLive logger writes, and the Fig. 6 sweep of the makespan model (one panel
# per swept parameter, template .dvc/plots/sweep.json). The page goes to dvc_plots/ (ignored).
plots:
  - training_loss:
      template: linear
      x: step
      y:
        metrics/train_live/plots/metrics/train/loss.tsv: loss
        metrics/train_live/plots/metrics/val/loss.tsv: loss
      title: Training and validation loss
      y_label: loss
  - validation_auc:
      template: linear
      x: step
      y:
        metrics/train_live/plots/metrics/val/attempt_auc.tsv: attempt_auc
        metrics/train_live/plots/metrics/val/window_auc.tsv: window_auc
      title: Validation ROC AUC (per attempt and per window)
      y_label: AUC
  - makespan_sweep:
      template: sweep
      x: value
      y:
        metrics/makespan_sweep.csv: saved_pct
      title: Makespan saved by preemption as each parameter sweeps (Fig. 6)
      x_label: parameter value
      y_label: saved (%)
