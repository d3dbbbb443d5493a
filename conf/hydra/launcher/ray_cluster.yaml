# Ray on a running cluster (our launcher, like `ray` but for the head node or a node of the
# cluster: address auto; docs/scaling.md says what the workers need installed):
#   python -m preempt.stages.train -m hydra/launcher=ray_cluster model=paper_fcn,gru seed=0,1,2 \
#       train.threads=4 +store=/shared/preempt/data/store hydra.sweep.dir=/shared/preempt/runs/x
defaults:
  - preempt_ray
  - _self_
ray:
  init:
    address: auto
    runtime_env:
      # what `preempt ablation` sets for its jobs; torch's threads come from train.threads
      env_vars: {OMP_NUM_THREADS: "1", MKL_NUM_THREADS: "1"}
  remote:
    num_cpus: 4
    num_gpus: 0
