# Which attempts the pipeline runs on: `dvc exp run -S dataset=sim` switches preprocess
# (and every stage that reads its store) to the simulated cell's attempts.
# `raw`, `preemptive_raw` and `store` are templated into dvc.yaml. `raw` holds the training
# and reactive verification folders, `preemptive_raw` the preemptive verification folder
# (for the public dataset both are the download).
name: real
raw: data/raw        # stage fetch's output: the public dataset
preemptive_raw: data/raw
store: data/store
