# Local parallel jobs (hydra-joblib-launcher, installed): one process per job; pass
# train.threads=1 so that the jobs do not oversubscribe the cores.
#   python -m preempt.stages.train -m hydra/launcher=joblib_local model=paper_fcn,khanna_fcn seed=0,1 \
#       train.threads=1 +store=data/store
defaults:
  - joblib
  - _self_
n_jobs: 2
backend: loky
