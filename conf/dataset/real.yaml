# Which attempts the pipeline runs on: `dvc exp run -S dataset=sim` switches preprocess
# (and the stages that read its store) to the simulated attempts of stage `collect`.
# `raw` and `store` are templated into dvc.yaml (${dataset.raw}, ${dataset.store}).
name: real
raw: data/raw        # stage fetch's output: the public dataset
store: data/store
# experiments (keys of data.experiments) that this dataset has
experiments: [training, reactive, preemptive]
