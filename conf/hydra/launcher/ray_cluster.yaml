# Ray via hydra-ray-launcher (pip install hydra-ray-launcher; not installed here), on a
# running cluster (`ray start --head` first; init address "auto"):
#   python -m preempt.stages.train -m hydra/launcher=ray_cluster model=paper_fcn,gru seed=0,1,2 \
#       +store=data/store
defaults:
  - ray
  - _self_
ray:
  init:
    address: auto
  remote:
    num_cpus: 4
    num_gpus: 0
