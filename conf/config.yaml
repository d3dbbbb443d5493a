# The single source of configuration. params.yaml is the composition of these defaults
# (DVC's Hydra integration rewrites it on `dvc exp run -S group=option`; after editing
# conf/ by hand run `preempt compose_params`). Keep hydra: and oc.env: resolvers
# interpolations out of conf/: they break DVC's composition.
defaults:
  - data: real
  - stats: paper
  - model: paper_fcn
  - train: paper
  - detect: paper
  - zoo: default
  - makespan: paper
  - sim: default
  - figures: default
  - dataset: real
  - ablation: default
  - _self_

seed: 0
