# SLURM via hydra-submitit-launcher (pip install hydra-submitit-launcher; not installed here):
#   python -m preempt.stages.train -m hydra/launcher=slurm_cluster model=paper_fcn,gru seed=0,1,2 \
#       +store=data/store
# Composed only when selected, so the defaults never need the plugin.
defaults:
  - submitit_slurm
  - _self_
timeout_min: 120
cpus_per_task: 8
gpus_per_node: 0
tasks_per_node: 1
mem_gb: 16
nodes: 1
partition: null
array_parallelism: 32
