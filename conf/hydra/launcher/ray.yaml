# Ray (our launcher, src/hydra_plugins/preempt_ray_launcher; docs/scaling.md): each job of
# the sweep is one Ray task. Without an address: RAY_ADDRESS, else the `ray start` cluster
# of this machine, else a new local Ray for the sweep.
#   python -m preempt.stages.train -m hydra/launcher=ray model=paper_fcn,khanna_fcn seed=0,1 \
#       train.threads=1 +store=data/store
#   ... hydra/launcher=ray hydra.launcher.ray.init.address=HEAD:6379   (a running cluster)
defaults:
  - preempt_ray
  - _self_
ray:
  init:
    address: null
    num_cpus: null       # a new local Ray's cores (null: all); left out for a cluster
  remote:
    num_cpus: 1          # cores each job reserves: match train.threads
